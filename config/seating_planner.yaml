# Parameters of the seating_planner node (declared in seating_planner/ros/params.py).
# Defaults: the paper's Example 2 (a 2.5 m x 2 m rectangle, unit mass and inertia).
# Start it with:  .venv/bin/seating_planner_node --ros-args --params-file config/seating_planner.yaml
# (or `make run`).  Every value can be changed at run time; an invalid value is refused
# with a reason and the old one stays in force.  Floats must be written with a decimal
# point (a parameter keeps the type it was declared with).
seating_planner:
  ros__parameters:
    part:
      mass: 1.0                 # [kg], > 0
      inertia: 1.0              # about the centre of mass [kg m^2], > 0
      boundary:
        kind: polygon           # polygon | bspline (closed uniform cubic)
        # Part frame (origin at the centre of mass), counter-clockwise, flat x0, y0, x1, y1, ...
        points: [-1.0, -1.0, 1.5, -1.0, 1.5, 1.0, -1.0, 1.0]
        max_segments: 1000      # boundaries with more points (segments) are refused
        # Or the part from a drawing (then kind, points and part.inertia are not used):
        file: ''                # .dxf or .svg; '': the points above
        layer: ''               # DXF layer or SVG id of the part; '': every curve
        units: ''               # mm, cm, m, in, ...; '': the file's own
        tolerance: 0.0          # chord tolerance of flattened curves [m]; 0: 1e-4 x size
      density: 0.0              # [kg/m^2] with a drawing: mass = density x area; 0: mass
    time_step: 1.0              # h [s]
    default_fixel_friction: 0.1  # used for a fixel whose friction is NaN [-]
    pusher:
      friction: 0.0             # Coulomb friction between pusher and part [-]
      tip:                      # the robot's tip in verified plans
        shape: ''               # round | flat | applied_force; '': round (hold), applied_force (strike)
        radius: 0.0             # round tip [m]; 0: 1 % of the part size
        width: 0.0              # flat tip across its line [m]; 0: 25 % of the part size
      approach_speed: 0.0       # speed limit of the tip along its line [m/s]; 0: size / 4 per s
      lateral_stiffness: 0.0    # [N/m] across the line (compliant robot); 0: held rigidly
    push_region:
      resolution: 0.01          # pieces shorter than this are not split further [m]
      max_push_points: 10       # ranked push points to report (a request's 0 means this)
      require_stability: false  # classify against the conservative stable seating set
      check_certainty: false    # check ranked pushes against every LCP solution (slower)
      time_budget: 1.0          # [s] per plan; then the result is partial (says its message)
    fixture_frame: fixture      # frame_id required on part_pose and fixels
    max_input_age: 1.0          # [s]; older part poses give STATUS_STALE_INPUT; 0: no check
    # Verified plans (action ~/plan_verified; ~/plan and the topics never verify): the
    # defaults of a PlanVerifiedPushes goal (a goal's zero / empty field means this value).
    execution:
      mode: hold                # hold: a constant force until seated | strike: an impulse
      seat_tolerance: 0.001     # gaps within this fraction of the part size count as seated
    verify:
      rollouts: 32              # MuJoCo rollouts per fully verified candidate push
      pose_uncertainty: [0.003, 0.003, 0.003]   # +- dx [m], dy [m], dtheta [rad]
      friction_uncertainty: 0.2  # +- relative error of every fixel friction
      pusher_friction_uncertainty: 0.0  # +- relative error of the pusher friction
      candidates: 10            # candidates verified with all rollouts
      seed: 0                   # equal seeds give equal verified plans
      threads: 1                # MuJoCo rollout threads: 1 leaves a core to ~/plan
      time_budget: 60.0         # [s] per verified plan; then the result is partial
