# A plate drawn in millimetres (120 x 80 mm, a 20 mm arc fillet, a 10 mm hole), seated
# against three round pins of the same drawing: every length comes from the DXF.
name: fillet_plate
time_step: 1.0
part:
  density: 7.85                 # [kg/m^2]: 1 mm steel plate; mass = density x net area
  pose: [0.002, 0.003, -0.03]   # x, y [m], theta [rad] of the part frame (the centroid)
  boundary: {file: fillet_plate.dxf, layer: PART}   # units: the file's ($INSUNITS mm)
fixels: {file: fillet_plate.dxf, layer: PINS, friction: 0.15}
pusher:
  friction: 0.1
push_region:
  resolution: 0.001
  max_push_points: 10
