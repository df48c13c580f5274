"""
The ROS 2 node and its parameters (the only part of the package that imports ROS).

:mod:`.node` (the ``seating_planner`` node: topics, the ``~/plan`` service, the
``~/plan_verified`` action) and :mod:`.params` (the parameter table, its checks and
the scenario a parameter set makes; it needs only the parameter messages, not rclpy).
May import everything below the front ends, :mod:`seating_planner.planner` and
:mod:`msg_adapters`; nothing else imports it.
"""
