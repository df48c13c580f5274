# The curved part of config/scenarios/curved_bspline.yaml read from its SVG (the cubic
# Beziers of its B-spline, read back exactly as a bspline boundary; pins in group PINS).
name: curved_bspline_svg
time_step: 1.0
part:
  mass: 1.0
  pose: [0.05, 0.06, 0.05]      # displaced up-right and turned 0.05 rad from the goal
  boundary: {file: curved_bspline.svg, layer: PART}
fixels: {file: curved_bspline.svg, layer: PINS, friction: 0.2}
pusher:
  friction: 0.0
push_region:
  resolution: 0.01
  max_push_points: 10
  require_stability: false
