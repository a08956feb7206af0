<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hrc_sim</name>
  <version>0.1.0</version>
  <description>Simulated Elfin 5 with command delay and limits, scenarios, synthetic D415 camera and bag replay.</description>
  <maintainer email="hrc@example.org">hrc developers</maintainer>
  <license>BSD-3-Clause</license>

  <exec_depend>hrc_kinematics</exec_depend>
  <exec_depend>hrc_avoidance</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>

  <exec_depend>hrc_ros</exec_depend>
  <exec_depend>hrc_perception</exec_depend>
  <exec_depend>hrc_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>

  <exec_depend>casadi-pip</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
