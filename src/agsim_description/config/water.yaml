# Tow-tank water model for agsim_sim (agsim_sim.water): a FIRST-ORDER model, not CFD. Off by default.
# Per collision primitive of the robot's links (spheres, cylinders, boxes of the URDF) below `level`:
#   buoyancy  rho * g * V * s          upward, at the primitive's centre
#   drag      -1/2 * rho * C_d * A * s * |v_r| * v_r   at the centre, v_r = point velocity - current
# s = submerged fraction of the primitive's vertical extent, A = its area projected on the plane
# normal to v_r. No added mass, no waves, no wake, no shielding between primitives.
water:
  enabled: false
  level: 1.286            # m, world z of the free surface (default: the tank rim, a full tank)
  density: 1000.0         # kg/m^3 (fresh water)
  drag_coefficient:       # C_d by primitive (sphere; cylinder in cross flow; box face-on)
    sphere: 0.47
    cylinder: 1.0
    box: 1.05
  current: [0.0, 0.0, 0.0]   # m/s world, the towing current (a constant flow; e.g. [0.5, 0, 0] along x)
