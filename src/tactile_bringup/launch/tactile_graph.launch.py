"""Launch the tactile graph on a full Jazzy install.

    ros2 launch tactile_bringup tactile_graph.launch.py [argument:=value ...]

Arguments (``ros2 launch tactile_bringup tactile_graph.launch.py --show-args`` lists them):

- ``params_file``: ROS 2 parameters YAML for every node (sections biotac_sim,
  texture_features, transfer_learner, bag_recorder); default the shipped example
  ``share/tactile_bringup/config/tactile_graph.yaml``. An argument below overrides the
  same parameter in it.
- ``objects_file``: the simulator's object library YAML; empty: the shipped 22 objects.
- ``time_scale``: simulated seconds per wall second. ≠ 1 makes the simulator publish
  ``/clock`` and puts the recorder on sim time; ``tactile_common.sim_time`` holds that one
  rule (no other node goes on sim time: the feature node windows trials by header stamps,
  the learner reads no clock).
- ``model_dir``: directory the learner persists in; empty: memory only.
- ``record``: bag directory to record the graph's topics into (must not exist); empty: no
  recording.
- ``storage``: the bag's storage plugin, ``sqlite3`` or ``mcap``.

Without the ros2 CLI, ``bringup`` (tactile_bringup/bringup.py) starts the same processes
with the same arguments (``--params-file``, ``--objects-file``, ``--time-scale``,
``--model-dir``, ``--record``, ``--storage``).
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution, PythonExpression
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare
from tactile_common.sim_time import clock_expression

ARGUMENTS = {
    "params_file": "ROS 2 parameters YAML for every node (an argument below overrides it)",
    "objects_file": "simulator object library YAML; empty: the shipped 22 objects",
    "time_scale": "simulated seconds per wall second; != 1 publishes /clock and puts the "
                  "recorder on sim time",
    "model_dir": "directory the learner persists its state in; empty: memory only",
    "record": "bag directory to record the graph's topics into (must not exist); empty: "
              "no recording",
    "storage": "bag storage plugin: sqlite3 or mcap",
}


def generate_launch_description() -> LaunchDescription:
    params_file = LaunchConfiguration("params_file")
    time_scale = LaunchConfiguration("time_scale")
    record = LaunchConfiguration("record")
    defaults = {
        "params_file": PathJoinSubstitution(
            [FindPackageShare("tactile_bringup"), "config", "tactile_graph.yaml"]),
        "objects_file": "", "time_scale": "1.0", "model_dir": "", "record": "",
        "storage": "sqlite3",
    }
    return LaunchDescription([
        *(DeclareLaunchArgument(name, default_value=defaults[name], description=text)
          for name, text in ARGUMENTS.items()),
        Node(
            package="biotac_driver_sim",
            executable="biotac_sim_node",
            parameters=[params_file, {
                "time_scale": ParameterValue(time_scale, value_type=float),
                "objects_file": ParameterValue(LaunchConfiguration("objects_file"),
                                               value_type=str),
            }],
            output="screen",
        ),
        Node(
            package="texture_features",
            executable="texture_features_node",
            parameters=[params_file],
            output="screen",
        ),
        Node(
            package="transfer_learner",
            executable="transfer_learner_node",
            parameters=[params_file, {
                "model_dir": ParameterValue(LaunchConfiguration("model_dir"), value_type=str),
            }],
            output="screen",
        ),
        Node(
            package="tactile_bags",
            executable="bag_recorder",
            condition=IfCondition(PythonExpression(["'", record, "' != ''"])),
            parameters=[params_file, {
                "path": ParameterValue(record, value_type=str),
                "storage": ParameterValue(LaunchConfiguration("storage"), value_type=str),
                "use_sim_time": ParameterValue(
                    PythonExpression(clock_expression(time_scale)), value_type=bool),
            }],
            output="screen",
        ),
    ])
