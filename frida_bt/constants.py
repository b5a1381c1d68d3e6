"""FRIDA's endpoint names, tuning constants and named joint poses.

Values come from FRIDA's frida_constants package (see the project's reference
notes).  Trees refer to them by name (``$SAFETY_HEIGHT``); Python code imports
them.  Nothing here imports anything heavy.
"""

from __future__ import annotations

import math

# ------------------------------------------------------------------ endpoints (ROS 2 names)
MANIPULATION_ACTION_SERVER = "/manipulation/manipulation_action_server"
PICK_MOTION_ACTION_SERVER = "/manipulation/pick_motion_action_server"
PLACE_MOTION_ACTION_SERVER = "/manipulation/place_motion_action_server"
POUR_MOTION_ACTION_SERVER = "/manipulation/pour_motion_action_server"
MOVE_TO_POSE_ACTION_SERVER = "/manipulation/move_to_pose_action_server"
MOVE_JOINTS_ACTION_SERVER = "/manipulation/move_joints_action_server"
GO_TO_HAND_ACTION_SERVER = "/manipulation/go_to_hand_action_server"
GRASP_DETECTION_SERVICE = "/manipulation/detect_grasps"
PICK_PERCEPTION_SERVICE = "/manipulation/pick_perception_service"
PLACE_PERCEPTION_SERVICE = "/manipulation/place_perception_service"
HEATMAP_PLACE_SERVICE = "/manipulation/heatmap_place_service"
GRIPPER_SET_STATE_SERVICE = "/manipulation/gripper/set_state"
ADD_COLLISION_OBJECT_SERVICE = "/manipulation/add_collision_objects"
REMOVE_COLLISION_OBJECT_SERVICE = "/manipulation/remove_collision_object"
ATTACH_COLLISION_OBJECT_SERVICE = "/manipulation/attach_collision_object"
GET_COLLISION_OBJECTS_SERVICE = "/manipulation/get_collision_objects"
TOGGLE_SERVO_SERVICE = "/manipulation/toggle_servo"
GET_JOINT_SERVICE = "/manipulation/get_joints"
DETECTION_HANDLER_SERVICE = "/vision/detection_handler"
CLEAR_OCTOMAP_SERVICE = "/clear_octomap"
GRIPPER_GRASP_STATE_TOPIC = "/gripper/grasp_state"
ZED_POINT_CLOUD_TOPIC = "/zed/zed_node/point_cloud/cloud_registered"
FLAT_GRASP_POSE_TOPIC = "/manipulation/flat_grasp_pose"

# ------------------------------------------------------------------ tuning constants
PICK_VELOCITY = 0.5
"""Maximum end-effector velocity during pick segments, m/s."""
PICK_ACCELERATION = 0.15
"""Maximum end-effector acceleration, m/s^2."""
PICK_PLANNER = "RRTConnect"
SCAN_ANGLE_VERTICAL = math.radians(30.0)
SCAN_ANGLE_HORIZONTAL = math.radians(30.0)
SAFETY_HEIGHT = 0.05
"""Minimum lift above the object after a grasp, metres."""
PICK_MIN_HEIGHT = 0.04
CUTLERY_PICK_MIN_HEIGHT = 0.002
PICK_MAX_DISTANCE = 1.0
"""Detections farther than this from the arm base are rejected, metres."""
PLACE_MAX_DISTANCE = 0.8
"""Heatmap search radius around the arm base, metres."""
SHELF_MIN_REACH = 0.40
SHELF_REACH_BASE = 0.75
SHELF_REACH_SLOPE = 0.25
AIM_STRAIGHT_FRONT_QUAT = (0.650, -0.290, 0.636, -0.299)
APPROACH_DISTANCE = 0.10
"""Pre-grasp stand-off along the approach axis, metres (seed: 10 cm above)."""
FLAT_GRASP_SAMPLES = 10
"""Flat-grasp poses averaged before a cutlery pick."""
GUARDED_DESCENT_SPEED = 0.02
"""Force-guarded descent speed, m/s."""
POUR_TILT = 3.0
"""Wrist rotation of a pour, rad (FRIDA: joint6 += 3.0, at least 1.0)."""
POUR_HEIGHT = 0.15
"""Pour pose height above the bowl rim, metres."""
HAND_OFFSET = 0.10
"""go_to_hand stand-off from the hand point, metres."""

# ------------------------------------------------------------------ object classes
CUTLERY_NAMES = ("fork", "knife", "spoon", "cutlery")
FLAT_OBJECT_NAMES = CUTLERY_NAMES + ("plate", "red_plate", "toothpaste", "sponge", "dishwasher_tab")
RIM_OBJECT_NAMES = ("basket", "laundry_basket", "bowl")

# ------------------------------------------------------------------ manipulation dispatch
TASK_PICK = "pick"
TASK_PICK_CLOSEST = "pick_closest"
TASK_PLACE = "place"
TASK_POUR = "pour"
TASK_TYPES = (TASK_PICK, TASK_PICK_CLOSEST, TASK_PLACE, TASK_POUR)

# ------------------------------------------------------------------ named joint poses
JOINT_NAMES = ("joint1", "joint2", "joint3", "joint4", "joint5", "joint6")


def _deg(*values: float) -> tuple[float, ...]:
    return tuple(math.radians(v) for v in values)


NAMED_POSES: dict[str, tuple[float, ...]] = {
    "table_stare": _deg(-90, -80, -70, 0, 50, 45),
    "nav_pose": _deg(-90, -70, -45, 0, 10, 45),
    "cutlery_stare": _deg(-90, -10, -170, 0, 100, 45),
    "front_stare": _deg(-90, -45, -90, 0, 0, 45),
    "front_low_stare": _deg(-90, -45, -90, 0, 35, 45),
    "look_side_stare": _deg(-180, -70, -45, 0, 30, 45),
    "carry_pose": _deg(-90, -70, -47, 0, -12, 45),
    "take_object": _deg(-90, -35, -35, 0, 26, 45),
}
"""FRIDA's named poses (xarm_configurations.py), radians j1..j6, in FRIDA's mount.

FRIDA's arm sits on its base with yaw +90 deg, so joint1 = -90 deg faces
forward.  The sim mounts the arm so that the table is in front of joint1 = -90
deg too, which keeps these poses meaningful unchanged.
"""


def public_constants() -> dict[str, object]:
    """Return every UPPER_CASE constant, as trees see them by ``$NAME``."""
    return {k: v for k, v in globals().items() if k.isupper() and not k.startswith("_")}

# ------------------------------------------------------------------ the simulated gripper
LINK_EEF = "xarm_gripper_base_link"
"""The sim arm's flange link (FRIDA's link_eef): where the gripper is mounted."""
GRASP_FRAME_OFFSET = 0.15
"""gripper_grasp_frame sits this far along link_eef's +z (between the finger pads), metres.

FRIDA's real gripper uses ee_link_offset 0.09; the sim's xArm gripper is longer.
Same orientation as link_eef: +z approach, +y closing axis."""
GRIPPER_MAX_OPENING = 0.085
"""Sim gripper pad-to-pad opening when fully open, metres (measured 84-87 mm)."""
HAND_BOX = ((-0.038, 0.038), (-0.086, 0.086), (-0.18, 0.012))
"""Bounds (x, y, z) in gripper_grasp_frame, metres, of the open gripper and link6: the hand
that comes down with a placed object (tests/motion re-derive it from the URDF)."""

# ------------------------------------------------------------------ ROS 2: standard topics and frida_bt extensions
# Added for `frida-bt serve sim`; the ros2 client reads the same names.  FRIDA has no endpoint for
# these, so they use standard types under /frida_bt (docs/ros2.md lists them as extensions).
ESTIMATE_FLAT_GRASP_SERVICE = "/manipulation/estimate_flat_grasp"
FIXED_DISTANCE_MOVE_SERVICE = "/manipulation/fixed_distance_move"
CLOCK_TOPIC = "/clock"
JOINT_STATES_TOPIC = "/joint_states"
GRIPPER_JOINT_NAME = "gripper"
"""/joint_states entry of the gripper: position = pad-to-pad opening (m), effort = 1 while both pads touch."""
SIM_NODE = "/frida_bt_sim"
"""The serve-sim node; its ROS parameters ``scene`` and ``seed`` say what the reset builds."""
FRIDA_BT_ORACLE_SERVICE = "/frida_bt/sim/oracle"
"""std_srvs/Trigger: ``message`` is the JSON of the sim world's oracle (ground truth)."""
FRIDA_BT_RESET_SERVICE = "/frida_bt/sim/reset"
"""std_srvs/Trigger: rebuild the world from the node's ``scene`` and ``seed`` parameters (t = 0)."""
FRIDA_BT_UPDATE_OCTOMAP_SERVICE = "/frida_bt/update_octomap"
"""std_srvs/Trigger: insert the camera's cloud into the occupancy map (scan_environment)."""
FRIDA_BT_MOTION_OPTIONS_NODE = "/frida_bt/motion_options"
"""Node whose ROS parameters carry the MotionOptions that MoveToPose/MoveJoints have no field for,
set (rcl_interfaces/SetParameters at ``<node>/set_parameters``) before the goal they apply to:
``allowed_contacts`` (string[], scene ids the arm may touch), ``min_fraction`` (double, cartesian
moves), ``max_tilt`` (double, rad), ``descent_speed`` and ``descent_max_distance`` (double, m/s
and m, for the next guarded descent)."""
FRIDA_BT_GUARDED_DESCENT_SERVICE = "/frida_bt/guarded_descent"
"""std_srvs/Trigger: descend straight down with the motion-options node's ``descent_speed`` until
contact or ``descent_max_distance``; ``message`` is the JSON {descended, contact, contact_z}."""
FRIDA_BT_STOP_SERVICE = "/frida_bt/stop"
"""std_srvs/Trigger: stop the arm where it is (the safe state after a cancel or a fault)."""
