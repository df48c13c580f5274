"""
How a robot executes a push, checked in time-resolved physics (MuJoCo).

:mod:`.config` (the ``pusher:``, ``execution:`` and ``verify:`` settings and the
execution modes), :mod:`.tip` (the tip's shape and its approach line),
:mod:`.mujoco_model` (the MuJoCo model of part, fixels and tip), :mod:`.verification`
(batched rollouts under uncertainty), :mod:`.jamming` (the static jamming test) and
:mod:`.verified_plan` (candidates screened, verified and ranked).  May import the
base, :mod:`seating_planner.dynamics`, :mod:`seating_planner.sets` and
:mod:`seating_planner.pushing`; MuJoCo is imported only when a push is rolled out.
"""
