"""Bring-up of the tactile graph: one process per node, started and stopped together."""
