"""Generated from hrc_bringup/graphs/real_elfin.yaml by hrc_bringup.ros_launch: do not edit (python -m hrc_bringup.ros_launch --write)."""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterFile
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    params = ParameterFile(PathJoinSubstitution(
        [FindPackageShare('hrc_bringup'), 'config', 'real_elfin.params.yaml']),
        allow_substs=True)
    return LaunchDescription([
        Node(package='realsense2_camera', executable='realsense2_camera_node', name='camera', namespace='camera',
             parameters=[params], output='screen'),
        Node(package='hrc_perception', executable='perception_node', name='perception_node',
             parameters=[params], output='screen'),
        Node(package='hrc_perception', executable='tf_publisher', name='tf_publisher',
             parameters=[params], output='screen'),
        Node(package='hrc_avoidance', executable='avoidance_node', name='avoidance_node',
             parameters=[params], output='screen'),
        Node(package='hrc_avoidance', executable='arm_adapter', name='arm_adapter',
             parameters=[params], output='screen'),
    ])
