# FRIDA's frida_interfaces/manipulation/msg/PlaceParams.msg at RoBorregos/home2 17dff8b6, field for field.
float32 table_height
float32 table_height_tolerance
bool is_shelf
bool is_trash
string close_to
string special_request
geometry_msgs/PoseStamped forced_pose
bool skip_initial_pose
