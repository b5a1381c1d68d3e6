# FRIDA's frida_interfaces/vision/msg/ObjectDetection.msg at RoBorregos/home2 17dff8b6, field for field.
int32 label
string label_text
float32 score
float32 ymin
float32 xmin
float32 ymax
float32 xmax
geometry_msgs/PointStamped point3d
