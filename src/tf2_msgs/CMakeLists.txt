# tf2_msgs from ros2/geometry2 (BSD-3-Clause, see LICENSE), commit 1b005c6556cf350d7670812ef30eefed8443a759,
# messages only: there is no tf2_msgs wheel, and hrc needs TFMessage for /tf and /tf_static.
# FrameGraph.srv and LookupTransform.action are left out (no tf2 buffer server here); on a
# standard Jazzy install use the distribution's tf2_msgs instead (same message definitions).
cmake_minimum_required(VERSION 3.8)
project(tf2_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TF2Error.msg"
  "msg/TFMessage.msg"
  DEPENDENCIES builtin_interfaces geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
