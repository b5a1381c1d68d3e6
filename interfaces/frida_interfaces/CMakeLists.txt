cmake_minimum_required(VERSION 3.16)
project(frida_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(action_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)
find_package(shape_msgs REQUIRED)
find_package(std_msgs REQUIRED)

# Every definition in msg/, srv/ and action/; the conformance test holds them against
# tests/ros2/frida_interfaces_17dff8b6.txt.
file(GLOB interface_files RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}"
  CONFIGURE_DEPENDS "msg/*.msg" "srv/*.srv" "action/*.action")
list(SORT interface_files)

# rclpy uses only the C type supports (an action and a service round trip across processes load
# no C++ one). The message packages found above register the C++ generator and the three C++ type
# supports as well, and compiling those is half the build's CPU time: drop them unless asked for.
option(FRIDA_INTERFACES_CXX "also generate the C++ headers and type supports" OFF)
if(NOT FRIDA_INTERFACES_CXX)
  list(FILTER AMENT_EXTENSIONS_rosidl_generate_idl_interfaces EXCLUDE
    REGEX "^rosidl_(generator_cpp|typesupport_cpp|typesupport_fastrtps_cpp|typesupport_introspection_cpp):")
endif()

rosidl_generate_interfaces(${PROJECT_NAME}
  ${interface_files}
  DEPENDENCIES action_msgs geometry_msgs sensor_msgs shape_msgs std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
