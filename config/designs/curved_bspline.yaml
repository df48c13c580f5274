# A design file (doc/fixture_design.md): scenarios/verified/curved_bspline.yaml without its
# fixels, plus design: where the pins may go on a modular plate.
#   seating-planner design config/designs/curved_bspline.yaml [--json] [--plot FILE.png]
# curved_bspline.yaml with held pushes verified in MuJoCo as a robot executes them: a round
# tip (radius 1 % of the part size) moved along a line fixed in the fixture frame,
# under the errors of a real cell: start pose +-0.01 m, +-0.01 m, +-0.02 rad
# (1 % of the part size 1 m; about a camera's error), fixel and pusher
# friction +-30 %; 32 rollouts per push.  The small errors of a precise cell:
# ../verified_small/.  See doc/verification.md.
# A curved part (closed uniform cubic B-spline, like the paper's Fig. 6) near three fixels.
# The control points are shifted so that the part frame's origin is the area centroid
# (the centre of mass of a uniform part); inertia = m * polar moment / area.
name: curved_bspline_design
time_step: 1.0
part:
  mass: 1.0
  inertia: 0.2948
  velocity: [0.0, 0.0, 0.0]
  pose: [0.05, 0.06, 0.05]      # displaced up-right and turned 0.05 rad from the goal
  boundary:
    kind: bspline               # segment i uses control points i..i+3 (mod n)
    points: [[-0.0757, -0.5799], [0.6243, -0.5299], [1.0243, 0.0201], [0.7243, 0.5701], [0.1243, 0.3701], [-0.3757, 0.6201], [-0.9757, 0.3201], [-0.8757, -0.3799]]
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
  pose_uncertainty: [0.01, 0.01, 0.02]
  friction_uncertainty: 0.3
  pusher_friction_uncertainty: 0.3
  candidates: 10                # verified with all 32 rollouts after screening
  seed: 0
design:
  fixels: 3
  friction: 0.2                 # every pin, as the shipped fixels
  plate:
    pitch: 0.1
    pin_radius: 0.04
    extent: [[-1.2, -0.9], [1.3, 0.9]]
    tolerance: 0.03              # pins of radius 0.04 to 0.07: an assorted pin set
  screen: 4                     # fixtures screened in MuJoCo
  screen_rollouts: 4             # rollouts per push in the screen
  verify_top: 2                 # fixtures verified with verify: above
