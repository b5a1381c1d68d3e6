# FRIDA's frida_interfaces/manipulation/msg/PickParams.msg at RoBorregos/home2 17dff8b6, field for field.
geometry_msgs/PointStamped object_point
string object_name
float32 max_distance
float32 min_distance
bool closest
bool largest
bool in_configuration
