"""Plumbing every package of the tactile graph shares: the BioTac frame layout, the one
BiotacAll codec, the QoS profiles, atomic writes and bounded reads, the rosbags type store."""
