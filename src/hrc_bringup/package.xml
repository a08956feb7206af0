<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hrc_bringup</name>
  <version>0.1.0</version>
  <description>The hrc command-line tool, launcher, parameter files and DDS profile.</description>
  <maintainer email="hrc@example.org">hrc developers</maintainer>
  <license>BSD-3-Clause</license>

  <exec_depend>hrc_kinematics</exec_depend>
  <exec_depend>hrc_avoidance</exec_depend>
  <exec_depend>hrc_ros</exec_depend>
  <exec_depend>hrc_perception</exec_depend>
  <exec_depend>hrc_sim</exec_depend>

  <exec_depend>hrc_interfaces</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-psutil</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
