# FRIDA's frida_interfaces/manipulation/msg/CollisionObject.msg at RoBorregos/home2 17dff8b6, field for field.
string id
string type
geometry_msgs/PoseStamped pose
geometry_msgs/Point dimensions
shape_msgs/Mesh mesh
string path_to_mesh
