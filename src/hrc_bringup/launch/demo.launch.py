"""Generated from hrc_bringup/graphs/demo.yaml by hrc_bringup.ros_launch: do not edit (python -m hrc_bringup.ros_launch --write)."""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterFile
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    params = ParameterFile(PathJoinSubstitution(
        [FindPackageShare('hrc_bringup'), 'config', 'demo.params.yaml']),
        allow_substs=True)
    return LaunchDescription([
        DeclareLaunchArgument('bag', default_value=PathJoinSubstitution(
            [FindPackageShare('hrc_bringup'), 'bags', 'synthetic_reach'])),
        Node(package='hrc_sim', executable='bag_replay', name='bag_replay',
             parameters=[params], respawn=True, respawn_delay=1.0, output='screen'),
        Node(package='hrc_perception', executable='perception_node', name='perception_node',
             parameters=[params], respawn=True, respawn_delay=1.0, output='screen'),
        Node(package='hrc_perception', executable='tf_publisher', name='tf_publisher',
             parameters=[params], output='screen'),
        Node(package='hrc_avoidance', executable='avoidance_node', name='avoidance_node',
             additional_env={'HRC_RT_PRIORITY': '50'},
             parameters=[params], output='screen'),
        Node(package='hrc_sim', executable='sim_node', name='sim_node',
             parameters=[params], output='screen'),
    ])
