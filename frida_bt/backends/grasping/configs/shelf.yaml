# Shelf grasps (FRIDA's ..._shelf.cfg: direction (1, 0, -0.25), threshold 0.95 rad):
# mostly frontal, slightly from above, never from straight above (the shelf ceiling).
approach:
  direction: radial
  direction_down: -0.25
  max_angle: 0.95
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
  weights: {antipodal: 0.25, centring: 0.15, approach: 0.25, clearance: 0.05, balance: 0.20, reach: 0.10}
