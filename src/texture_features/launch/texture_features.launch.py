"""Launch the texture_features_node node alone on a full Jazzy install.

    ros2 launch texture_features texture_features.launch.py

Launch arguments become node parameters of the same name and type (see the README's
node table).
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

ARGUMENTS = {"grace_s": ("0.05", float)}


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription(
        [
            *(DeclareLaunchArgument(name, default_value=v) for name, (v, _) in ARGUMENTS.items()),
            Node(
                package="texture_features",
                executable="texture_features_node",
                parameters=[{
                    name: ParameterValue(LaunchConfiguration(name), value_type=kind)
                    for name, (_, kind) in ARGUMENTS.items()
                }],
                output="screen",
            ),
        ]
    )
