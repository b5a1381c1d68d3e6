# Top-down grasps (FRIDA's frida_eigen_params_custom_gripper.cfg: approach within
# 0.52 rad of straight down).  Units: metres, radians.  Keys and defaults: config.py.
approach:
  direction: [0.0, 0.0, -1.0]
  max_angle: 0.52
sampling:
  num_samples: 250
  voxel_size: 0.004
  nn_radius: 0.015
  hand_axes: [curvature, normal, axis]   # axis: top-down hands across an upright body (cups, mugs)
  num_orientations: 8
  num_finger_placements: 10
filters:
  max_aperture: 0.078
  friction_cone: 0.60    # 34 deg: sim friction mu = 1 gives 45 deg; GPD labels with 20 deg on full clouds
  min_contacts: 4
  table_clearance: 0.004
  low_grip_gap: 0.015    # closed tips this near the table: grip a low body where the pads end up closed
  low_grip_patch: 0.010  # and its seen side patches need only span this
scoring:
  weights: {antipodal: 0.25, centring: 0.15, approach: 0.15, clearance: 0.10, balance: 0.20, reach: 0.15}
