"""Record the tactile graph's topics into a new bag on a full Jazzy install.

    ros2 launch tactile_bags bag_recorder.launch.py path:=run.bag [storage:=mcap]

The recorder files messages by sim time, so it follows the simulator's /clock; without the
ros2 CLI, `bag_recorder --ros-args -p path:=run.bag -p use_sim_time:=true` does the same.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description() -> LaunchDescription:
    recorder = Node(
        package="tactile_bags",
        executable="bag_recorder",
        parameters=[{
            "path": LaunchConfiguration("path"),
            "storage": LaunchConfiguration("storage"),
            "use_sim_time": True,
        }],
        output="screen",
    )
    return LaunchDescription([
        DeclareLaunchArgument("path", description="bag directory to create (must not exist)"),
        DeclareLaunchArgument("storage", default_value="sqlite3"),
        recorder,
    ])
