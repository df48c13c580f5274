# The L-bracket of config/scenarios/l_bracket.yaml read from its drawing (millimetres; the
# part on layer PART, round pins on layer PINS, at the goal pose): no typed geometry. The
# part frame is the outline's area centroid; the inertia follows from the outline.
name: l_bracket_dxf
time_step: 1.0
part:
  mass: 1.0
  pose: [0.02, 0.06, -0.06]      # x, y [m], theta [rad]: turned clockwise, corner lifted
  boundary: {file: l_bracket.dxf, layer: PART}
fixels: {file: l_bracket.dxf, layer: PINS, friction: 0.15}
pusher:
  friction: 0.1
push_region:
  resolution: 0.01
  max_push_points: 10
  require_stability: false
