<?xml version="1.0"?>
<package format="3">
  <name>frida_interfaces</name>
  <version>0.1.0</version>
  <description>
    The part of FRIDA's frida_interfaces (RoBorregos/home2 17dff8b6) that manipulation uses,
    field for field, so that frida_bt and FRIDA's own nodes speak the same wire types.
  </description>
  <maintainer email="frida-bt@users.noreply.github.com">frida_bt</maintainer>
  <license>MIT</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <build_depend>rosidl_default_generators</build_depend>
  <exec_depend>rosidl_default_runtime</exec_depend>

  <depend>action_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>shape_msgs</depend>
  <depend>std_msgs</depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
