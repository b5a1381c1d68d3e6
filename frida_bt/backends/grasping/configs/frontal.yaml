# Frontal grasps (FRIDA's ..._testing.cfg: direction (1, 0, 0) in its base_link, i.e.
# away from the robot; here 'radial', horizontally from the arm base to the object,
# because the sim's table lies along -y).  Units: metres, radians.
approach:
  direction: radial
  direction_down: 0.0
  max_angle: 0.52
sampling:
  num_samples: 250
  voxel_size: 0.004
  nn_radius: 0.015
  hand_axes: [curvature, normal]
  num_orientations: 8
  num_finger_placements: 10
filters:
  max_aperture: 0.078
  friction_cone: 0.60
  min_contacts: 4
  table_clearance: 0.006
scoring:
  weights: {antipodal: 0.25, centring: 0.15, approach: 0.15, clearance: 0.10, balance: 0.20, reach: 0.15}
