"""The graph's topic names, written once: every node, bag tool and client uses these.

A node that publishes under its own name (``~/descriptors``) still publishes here by
default; a remapped or renamed node moves its own topic, not these names.
"""

from typing import Final

TACTILE: Final[str] = "/rh/tactile"
"""BiotacAll frames at 100 Hz (sensor-data QoS)."""
JOINT_STATES: Final[str] = "/joint_states"
"""The hand's JointState stream (sensor-data QoS)."""
TRIAL: Final[str] = "/exploration/trial"
"""ExplorationTrial events: start, slide, end of each exploration (reliable)."""
DESCRIPTORS: Final[str] = "/texture_features/descriptors"
"""One TextureDescriptor per trial, from the feature node (reliable)."""
RECOGNITION: Final[str] = "/transfer_learner/recognition"
"""One TextureRecognition per classified trial, from the learner (reliable)."""
CLOCK: Final[str] = "/clock"
"""Simulated or replayed time, for nodes on use_sim_time."""
DIAGNOSTICS: Final[str] = "/diagnostics"
"""Each node's DiagnosticArray."""
