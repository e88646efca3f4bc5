"""The one rule for simulated time: who publishes ``/clock`` and who runs on it.

The simulator publishes ``/clock`` exactly when its ``time_scale`` is not 1; a node that
files data by ROS time (the bag recorder) sets ``use_sim_time`` exactly then, so it follows
the simulator and never waits on a ``/clock`` nobody publishes. No other node of the graph
goes on sim time: the simulator is the clock, the feature node windows trials by header
stamps and the learner reads no clock, so ``/clock`` would only cost them its traffic.

``publishes_clock`` is the rule in Python (simulator, ``bringup``, ``demo``);
``clock_expression`` is the same comparison as a launch ``PythonExpression`` for the launch
file, whose ``time_scale`` is a substitution (tests/test_launch_files.py checks that the
two agree).
"""

from __future__ import annotations

from typing import Any

CLOCK_EXPRESSION = ("float('", "') != 1.0")
"""The rule as the text around the time_scale substitution of a PythonExpression."""


def publishes_clock(time_scale: float | str) -> bool:
    """Whether the simulator publishes /clock, hence whether recorders use sim time."""
    return float(time_scale) != 1.0


def clock_expression(time_scale: Any) -> list[Any]:
    """The PythonExpression parts that evaluate ``publishes_clock`` on a substitution."""
    return [CLOCK_EXPRESSION[0], time_scale, CLOCK_EXPRESSION[1]]
