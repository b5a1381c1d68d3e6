# FRIDA's frida_interfaces/vision/msg/ObjectDetectionArray.msg at RoBorregos/home2 17dff8b6, field for field.
ObjectDetection[] detections
