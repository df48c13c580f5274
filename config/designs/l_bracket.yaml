# A design file (doc/fixture_design.md): scenarios/verified/l_bracket.yaml without its
# fixels, plus design: where the pins may go on a modular plate.
#   seating-planner design config/designs/l_bracket.yaml [--json] [--plot FILE.png]
# l_bracket.yaml with held pushes verified in MuJoCo as a robot executes them: a round
# tip (radius 1 % of the part size) moved along a line fixed in the fixture frame,
# under the errors of a real cell: start pose +-0.0125 m, +-0.0125 m, +-0.02 rad
# (1 % of the part size 1.25 m; about a camera's error), fixel and pusher
# friction +-30 %; 32 rollouts per push.  The small errors of a precise cell:
# ../verified_small/.  See doc/verification.md.
# An L-shaped bracket (long leg along x, short leg up at the left), part frame at its
# centroid, seated against a left stop and two floor fixels under the long leg.
name: l_bracket_design
time_step: 1.0
part:
  mass: 1.0
  inertia: 0.5208               # uniform L of area 1.5 m^2 about its centroid [kg m^2]
  velocity: [0.0, 0.0, 0.0]
  pose: [0.02, 0.06, -0.06]      # x, y [m], theta [rad]: turned clockwise, corner lifted
  boundary:
    kind: polygon
    points: [[-0.75, -0.5], [1.25, -0.5], [1.25, 0.0], [-0.25, 0.0], [-0.25, 1.0], [-0.75, 1.0]]
pusher:
  friction: 0.1
  tip: {shape: round}           # or {shape: flat} (a plate), {shape: applied_force}
push_region:
  resolution: 0.01
  max_push_points: 10
  require_stability: false
execution:
  mode: hold                    # a constant force held until seated and at rest
  seat_tolerance: 0.001         # gaps within 0.1 % of the part size count as seated
verify:
  rollouts: 32
  pose_uncertainty: [0.0125, 0.0125, 0.02]
  friction_uncertainty: 0.3
  pusher_friction_uncertainty: 0.3
  candidates: 10                # verified with all 32 rollouts after screening
  seed: 0
design:
  fixels: 3
  friction: 0.15                 # every pin, as the shipped fixels
  plate:
    pitch: 0.25
    pin_radius: 0.05
    extent: [[-1.05, -0.8], [1.55, 1.3]]   # holes at -1.05 + 0.25 i, -0.8 + 0.25 j
    tolerance: 0.005
  screen: 4                     # fixtures screened in MuJoCo
  screen_rollouts: 4             # rollouts per push in the screen
  verify_top: 2                 # fixtures verified with verify: above
