# curved_bspline.yaml with held pushes verified in MuJoCo as a robot executes them: a round
# tip (radius 1 % of the part size) moved along a line fixed in the fixture frame,
# under the errors of a real cell: start pose +-0.01 m, +-0.01 m, +-0.02 rad
# (1 % of the part size 1 m; about a camera's error), fixel and pusher
# friction +-30 %; 32 rollouts per push.  The small errors of a precise cell:
# ../verified_small/.  See doc/verification.md.
# A curved part (closed uniform cubic B-spline, like the paper's Fig. 6) near three fixels.
# The control points are shifted so that the part frame's origin is the area centroid
# (the centre of mass of a uniform part); inertia = m * polar moment / area.
name: curved_bspline_verified
time_step: 1.0
part:
  mass: 1.0
  inertia: 0.2948
  velocity: [0.0, 0.0, 0.0]
  pose: [0.05, 0.06, 0.05]      # displaced up-right and turned 0.05 rad from the goal
  boundary:
    kind: bspline               # segment i uses control points i..i+3 (mod n)
    points: [[-0.0757, -0.5799], [0.6243, -0.5299], [1.0243, 0.0201], [0.7243, 0.5701], [0.1243, 0.3701], [-0.3757, 0.6201], [-0.9757, 0.3201], [-0.8757, -0.3799]]
fixels:                         # fixture frame; gaps follow from the boundary and the pose
  - position: [-0.896534319, -0.027816834]   # on the boundary (segment 5, tau 0.5) at the goal, 1 um outside
    normal: [0.9858211698, 0.1677993480]
    friction: 0.2
  - position: [-0.092366766, -0.538234328]   # on the boundary (segment 7, tau 0.0) at the goal, 1 um outside
    normal: [0.0995037190, 0.9950371902]
    friction: 0.2
  - position: [0.803467479, -0.244483917]   # on the boundary (segment 0, tau 0.5) at the goal, 1 um outside
    normal: [-0.8123237336, 0.5832067831]
    friction: 0.2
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
