# FRIDA's frida_interfaces/manipulation/msg/PourParams.msg at RoBorregos/home2 17dff8b6, field for field.
string object_name
string bowl_name
bool object_already_grasped
