<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<!-- From ros2/geometry2 tf2_msgs (BSD-3-Clause, LICENSE), messages only; built into the venv
     by make setup because there is no tf2_msgs wheel. Not built by colcon in an hrc workspace
     on a Jazzy install (COLCON_IGNORE): the distribution's tf2_msgs is used there. -->
<package format="3">
  <name>tf2_msgs</name>
  <version>0.39.1</version>
  <description>tf2_msgs (messages only, from ros2/geometry2)</description>
  <maintainer email="hrc@example.org">hrc developers</maintainer>
  <license>BSD-3-Clause</license>
  <url type="repository">https://github.com/ros2/geometry2</url>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
