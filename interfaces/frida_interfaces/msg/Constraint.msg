# FRIDA's frida_interfaces/manipulation/msg/Constraint.msg at RoBorregos/home2 17dff8b6, field for field.
geometry_msgs/Quaternion orientation
string frame_id
string target_link
float64[] tolerance_orientation
float64 weight
int32 parameterization
