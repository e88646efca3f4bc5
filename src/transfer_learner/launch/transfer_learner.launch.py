"""Launch the transfer_learner_node node alone on a full Jazzy install.

    ros2 launch transfer_learner transfer_learner.launch.py

Launch arguments become node parameters of the same name and type (see the README's
node table).
"""

from launch import LaunchDescription
from tactile_common.launch import node_with_arguments

ARGUMENTS = {"model_dir": ("", str), "method": ("hybrid", str), "topic_learning": ("auto", str)}


def generate_launch_description() -> LaunchDescription:
    return node_with_arguments("transfer_learner", "transfer_learner_node", ARGUMENTS)
