"""Launch the texture_features_node node alone on a full Jazzy install.

    ros2 launch texture_features texture_features.launch.py

Launch arguments become node parameters of the same name and type (see the README's
node table).
"""

from launch import LaunchDescription
from tactile_common.launch import node_with_arguments

ARGUMENTS = {"grace_s": ("0.01", float)}


def generate_launch_description() -> LaunchDescription:
    return node_with_arguments("texture_features", "texture_features_node", ARGUMENTS)
