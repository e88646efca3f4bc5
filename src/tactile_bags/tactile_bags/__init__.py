"""rosbag2 bags of the tactile graph: recording, replaying and repairing them."""
