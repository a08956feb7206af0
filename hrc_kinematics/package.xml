<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hrc_kinematics</name>
  <version>0.1.0</version>
  <description>Elfin 5 and planar robot models, kinematics and capsule geometry for hrc.</description>
  <maintainer email="hrc@example.org">hrc developers</maintainer>
  <license>BSD-3-Clause</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numba</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
