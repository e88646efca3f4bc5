"""The launch description of one node whose launch arguments are its parameters.

The packages' single-node launch files (``ros2 launch <package> <file>``) differ only in
the package, the executable and which parameters they expose; this builds the rest from
launch's and launch_ros' documented actions. Each argument is declared with its default
and handed to the node as the parameter of the same name, typed by ``ParameterValue`` (a
launch argument is a string; ``time_scale:=2`` must reach the node as a float).
"""

from __future__ import annotations

from collections.abc import Mapping

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

Arguments = Mapping[str, tuple[str, type]]
"""Launch argument (= parameter) name -> (default as text, parameter type)."""


def node_with_arguments(package: str, executable: str, arguments: Arguments) -> LaunchDescription:
    """Declare ``arguments`` and start ``package``'s ``executable`` with them as parameters."""
    return LaunchDescription([
        *(DeclareLaunchArgument(name, default_value=default)
          for name, (default, _) in arguments.items()),
        Node(
            package=package,
            executable=executable,
            parameters=[{
                name: ParameterValue(LaunchConfiguration(name), value_type=kind)
                for name, (_, kind) in arguments.items()
            }],
            output="screen",
        ),
    ])
