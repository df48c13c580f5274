# l_bracket.yaml verified as before the robot-tip model: the push a force fixed to a
# point of the part (a robot that knows the pose error), under the small errors of
# a precise cell: start pose +-0.00375 m, +-0.00375 m, +-0.003 rad (0.003 x the part
# size 1.25 m), fixel friction +-20 %; 32 rollouts per push.  Kept for
# comparison with ../verified/ (a round tip, a real cell's errors).
# See doc/verification.md.
# An L-shaped bracket (long leg along x, short leg up at the left), part frame at its
# centroid, seated against a left stop and two floor fixels under the long leg.
name: l_bracket_verified_small
time_step: 1.0
part:
  mass: 1.0
  inertia: 0.5208               # uniform L of area 1.5 m^2 about its centroid [kg m^2]
  velocity: [0.0, 0.0, 0.0]
  pose: [0.02, 0.06, -0.06]      # x, y [m], theta [rad]: turned clockwise, corner lifted
  boundary:
    kind: polygon
    points: [[-0.75, -0.5], [1.25, -0.5], [1.25, 0.0], [-0.25, 0.0], [-0.25, 1.0], [-0.75, 1.0]]
fixels:
  - position: [-0.75, 0.5]      # left stop, on the short leg's outer edge
    normal: [1.0, 0.0]
    friction: 0.15
  - position: [-0.5, -0.5]      # floor, under the corner
    normal: [0.0, 1.0]
    friction: 0.15
  - position: [1.0, -0.5]       # floor, near the end of the long leg
    normal: [0.0, 1.0]
    friction: 0.15
pusher:
  friction: 0.1
  tip: {shape: applied_force}
push_region:
  resolution: 0.01
  max_push_points: 10
  require_stability: false
execution:
  mode: hold                    # a constant force held until seated and at rest
  seat_tolerance: 0.001         # gaps within 0.1 % of the part size count as seated
verify:
  rollouts: 32
  pose_uncertainty: [0.00375, 0.00375, 0.003]
  friction_uncertainty: 0.2
  candidates: 10                # verified with all 32 rollouts after screening
  seed: 0
