# FRIDA's frida_interfaces/manipulation/msg/ManipulationTask.msg at RoBorregos/home2 17dff8b6, field for field.
int8 PICK=0
int8 PICK_CLOSEST=1
int8 PLACE=2
int8 POUR=3
