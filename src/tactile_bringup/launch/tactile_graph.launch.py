"""Launch the tactile graph on a full Jazzy install.

    ros2 launch tactile_bringup tactile_graph.launch.py


Arguments: time_scale (simulator speed-up; publishes /clock at 40 Hz when ≠ 1),
model_dir (learner persistence). No node is put on sim time: the simulator is the clock,
the feature node windows trials by header stamps and the learner reads no clock, so
use_sim_time would only cost them the /clock traffic. Without the ros2 CLI, `bringup`
(tactile_bringup/bringup.py, `--time-scale`) starts the same processes.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue


def generate_launch_description() -> LaunchDescription:
    time_scale = LaunchConfiguration("time_scale")
    model_dir = LaunchConfiguration("model_dir")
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
                output="screen",
            ),
            Node(
                package="transfer_learner",
                executable="transfer_learner_node",
                parameters=[{"model_dir": ParameterValue(model_dir, value_type=str)}],
                output="screen",
            ),
        ]
    )
