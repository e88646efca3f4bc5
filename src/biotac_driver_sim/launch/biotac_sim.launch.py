"""Launch the biotac_sim_node node alone on a full Jazzy install.

    ros2 launch biotac_driver_sim biotac_sim.launch.py

Launch arguments become node parameters of the same name and type (see the README's
node table).
"""

from launch import LaunchDescription
from tactile_common.launch import node_with_arguments

ARGUMENTS = {"time_scale": ("1.0", float), "seed": ("0", int), "sliding_duration_s": ("3.0", float),
             "clock_rate_hz": ("40.0", float)}


def generate_launch_description() -> LaunchDescription:
    return node_with_arguments("biotac_driver_sim", "biotac_sim_node", ARGUMENTS)
