"""Launch the biotac_sim_node node alone on a full Jazzy install.

    ros2 launch biotac_driver_sim biotac_sim.launch.py

Launch arguments become node parameters of the same name and type (see the README's
node table).
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

ARGUMENTS = {"time_scale": ("1.0", float), "seed": ("0", int), "sliding_duration_s": ("3.0", float),
             "clock_rate_hz": ("40.0", float)}


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription(
        [
            *(DeclareLaunchArgument(name, default_value=v) for name, (v, _) in ARGUMENTS.items()),
            Node(
                package="biotac_driver_sim",
                executable="biotac_sim_node",
                parameters=[{
                    name: ParameterValue(LaunchConfiguration(name), value_type=kind)
                    for name, (_, kind) in ARGUMENTS.items()
                }],
                output="screen",
            ),
        ]
    )
