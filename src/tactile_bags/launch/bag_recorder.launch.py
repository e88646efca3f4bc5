"""Record the tactile graph's topics into a new bag on a full Jazzy install.

    ros2 launch tactile_bags bag_recorder.launch.py path:=run.bag [storage:=mcap] \
        [use_sim_time:=true]

Arguments: ``path`` the bag directory to create (must not exist); ``storage`` sqlite3 or
mcap; ``use_sim_time`` false (default, as for any ROS 2 node): messages are filed by wall
time, for a simulator at time_scale 1 or a real hand, which publish no /clock; true: by
/clock, for a simulator at time_scale ≠ 1 or ``bag_replay`` (messages before the first
/clock are counted, not recorded). Without the ros2 CLI, ``bag_recorder --ros-args -p
path:=run.bag [-p use_sim_time:=true]`` does the same.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

ARGUMENTS = {
    "path": (None, str, "bag directory to create (must not exist)"),
    "storage": ("sqlite3", str, "bag storage plugin: sqlite3 or mcap"),
    "use_sim_time": ("false", bool, "file messages by /clock (simulator at time_scale != 1, "
                                    "bag_replay) instead of wall time"),
}


def generate_launch_description() -> LaunchDescription:
    declared = [DeclareLaunchArgument(name, description=text) if default is None
                else DeclareLaunchArgument(name, default_value=default, description=text)
                for name, (default, _, text) in ARGUMENTS.items()]
    recorder = Node(
        package="tactile_bags",
        executable="bag_recorder",
        parameters=[{name: ParameterValue(LaunchConfiguration(name), value_type=kind)
                     for name, (_, kind, _) in ARGUMENTS.items()}],
        output="screen",
    )
    return LaunchDescription([*declared, recorder])
