"""Launch the tactile graph on a full Jazzy install.

    ros2 launch tactile_bringup tactile_graph.launch.py


Arguments: params_file (a ROS 2 parameters YAML given to every node, optional),
time_scale (simulator speed-up, publishes /clock when > 1), model_dir (learner persistence).
Without the ros2 CLI, `bringup` (tactile_bringup/bringup.py) starts the same processes.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue


def generate_launch_description() -> LaunchDescription:
    time_scale = LaunchConfiguration("time_scale")
    model_dir = LaunchConfiguration("model_dir")
    use_sim_time = PythonExpression([time_scale, " > 1.0"])
    return LaunchDescription(
        [
            DeclareLaunchArgument("time_scale", default_value="1.0"),
            DeclareLaunchArgument("model_dir", default_value=""),
            Node(
                package="biotac_driver_sim",
                executable="biotac_sim_node",
                parameters=[{"time_scale": ParameterValue(time_scale, value_type=float)}],
                output="screen",
            ),
            Node(
                package="texture_features",
                executable="texture_features_node",
                parameters=[{"use_sim_time": use_sim_time}],
                output="screen",
            ),
            Node(
                package="transfer_learner",
                executable="transfer_learner_node",
                parameters=[{
                    "use_sim_time": use_sim_time,
                    "model_dir": ParameterValue(model_dir, value_type=str),
                }],
                output="screen",
            ),
        ]
    )
