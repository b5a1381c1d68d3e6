# FRIDA's frida_interfaces/manipulation/msg/GripperGraspState.msg at RoBorregos/home2 17dff8b6, field for field.
bool object_detected
