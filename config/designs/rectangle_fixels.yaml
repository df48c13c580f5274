# A design file (doc/fixture_design.md): scenarios/verified/rectangle_fixels.yaml without its
# fixels, plus design: where the pins may go on a modular plate.
#   seating-planner design config/designs/rectangle_fixels.yaml [--json] [--plot FILE.png]
# rectangle_fixels.yaml with held pushes verified in MuJoCo as a robot executes them: a round
# tip (radius 1 % of the part size) moved along a line fixed in the fixture frame,
# under the errors of a real cell: start pose +-0.015 m, +-0.015 m, +-0.02 rad
# (1 % of the part size 1.5 m; about a camera's error), fixel and pusher
# friction +-30 %; 32 rollouts per push.  The small errors of a precise cell:
# ../verified_small/.  See doc/verification.md.
# The paper's Example 2 rectangle given geometrically: the fixels of Fig. 3 and the part's
# pose; the gaps and contact points follow from ray casting along the fixel normals.
name: rectangle_fixels_design
time_step: 1.0
part:
  mass: 1.0
  inertia: 1.0
  velocity: [0.0, 0.0, 0.0]
  pose: [0.05, 0.06, -0.06]     # x, y [m], theta [rad] of the part frame in the fixture frame
  boundary:
    kind: polygon
    points: [[-1.0, -1.0], [1.5, -1.0], [1.5, 1.0], [-1.0, 1.0]]
pusher:
  friction: 0.0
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
  pose_uncertainty: [0.015, 0.015, 0.02]
  friction_uncertainty: 0.3
  pusher_friction_uncertainty: 0.3
  candidates: 10                # verified with all 32 rollouts after screening
  seed: 0
design:
  fixels: 3
  friction: 0.1                 # every pin, as the shipped fixels
  plate:
    pitch: 0.25
    pin_radius: 0.05
    extent: [[-1.05, -1.05], [1.7, 1.3]]   # holes at -1.05 + 0.25 i, -1.05 + 0.25 j
    tolerance: 0.005
  screen: 8                     # fixtures screened in MuJoCo
  screen_rollouts: 8            # rollouts per push in the screen
  verify_top: 4                 # fixtures verified with verify: above
