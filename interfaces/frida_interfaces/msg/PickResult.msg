# FRIDA's frida_interfaces/manipulation/msg/PickResult.msg at RoBorregos/home2 17dff8b6, field for field.
geometry_msgs/PoseStamped pick_pose
float32 grasp_score
string object_name
float32 object_pick_height
float32 object_height
