"""What every node executable of the graph shares: parameter tables, ``main``, diagnostics.

A node declares its parameters as one table of (name, default, descriptor) rows, so a
reader sees every setting, its range and whether it is read-only in one place. ``run_node``
is the whole of each executable's ``main``: a start-up error is one line on stderr and exit
code 1; Ctrl-C, SIGTERM (rclpy's handlers shut the context down) and an external shutdown
end the spin cleanly; the node is destroyed and rclpy shut down whatever happened.
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable, Mapping, Sequence
from types import FrameType
from typing import Any, TypeVar

import rclpy
import rclpy.exceptions
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.executors import Executor, ExternalShutdownException
from rclpy.node import Node

N = TypeVar("N", bound=Node)
SHUTDOWN_WAIT_S = 2.0
"""Longest wait at shutdown for an executor's callbacks still running."""
ParameterRow = tuple[str, Any, ParameterDescriptor]
"""(name, default, descriptor) of one declared parameter."""


def described(
    text: str, read_only: bool = True, choices: Sequence[str] = ()
) -> ParameterDescriptor:
    """A descriptor without a range; ``choices`` are named at the end of the description."""
    if choices:
        text += f" One of: {', '.join(choices)}."
    return ParameterDescriptor(description=text, read_only=read_only)


def float_range(lo: float, hi: float, text: str, read_only: bool = True) -> ParameterDescriptor:
    """A float parameter limited to [lo, hi] (any step)."""
    return ParameterDescriptor(
        description=text, read_only=read_only,
        floating_point_range=[FloatingPointRange(from_value=lo, to_value=hi, step=0.0)])


def int_range(lo: int, hi: int, text: str, read_only: bool = True) -> ParameterDescriptor:
    """An integer parameter limited to [lo, hi]."""
    return ParameterDescriptor(
        description=text, read_only=read_only,
        integer_range=[IntegerRange(from_value=lo, to_value=hi, step=1)])


def declare_parameters(node: Node, rows: Sequence[ParameterRow]) -> dict[str, Any]:
    """Declare the table's parameters and return their values (overrides applied).

    rclpy checks each override against its descriptor's range: a value out of range is a
    ParameterException, which ``run_node`` reports as a start-up error.
    """
    for name, default, descriptor in rows:
        descriptor.name = name
        node.declare_parameter(name, default, descriptor)
    return {name: node.get_parameter(name).value for name, _, _ in rows}


def diagnostics(node: Node, level: bytes, message: str,
                values: Mapping[str, object]) -> DiagnosticArray:
    """One /diagnostics message: a status named after the node, values as strings."""
    status = DiagnosticStatus(level=level, name=node.get_name(), hardware_id=node.get_name(),
                              message=message)
    status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
    array = DiagnosticArray(status=[status])
    array.header.stamp = node.get_clock().now().to_msg()
    return array


def _interrupt(_signum: int, _frame: FrameType | None) -> None:
    raise KeyboardInterrupt


def run_node(
    make: Callable[[], N], refused: str, errors: tuple[type[Exception], ...] = (), *,
    args: list[str] | None = None, executor: Callable[[], Executor] | None = None,
    on_exit: Callable[[N], None] | None = None, sigterm_interrupts: bool = False,
) -> None:
    """Init rclpy, build the node, spin it until shutdown, destroy it.

    ``errors`` (and rclpy's ParameterException) raised while building are printed as
    ``refused`` + the message and end the process with code 1. ``executor`` makes the
    executor to spin (default: rclpy.spin's single-threaded one). ``on_exit`` runs before
    the node is destroyed, after any end of the spin. ``sigterm_interrupts`` turns SIGTERM
    into KeyboardInterrupt, so the spin ends while the context, and /rosout, still work.
    """
    rclpy.init(args=args)
    if sigterm_interrupts:
        signal.signal(signal.SIGTERM, _interrupt)
    refusals: tuple[type[Exception], ...] = (*errors, rclpy.exceptions.ParameterException)
    try:
        node = make()
    except refusals as exc:
        print(f"{refused}{exc}", file=sys.stderr)
        rclpy.try_shutdown()
        raise SystemExit(1) from None
    spinner = None
    try:
        if executor is None:
            rclpy.spin(node)
        else:
            spinner = executor()
            spinner.add_node(node)
            spinner.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if spinner is not None:
            # A multi-threaded executor's workers may still run callbacks when spin() ends;
            # shutdown() is the documented wait for them (rclpy 7.1.x returns at once, so a
            # callback cut off by destroy_node() may still log "exception was never retrieved").
            spinner.shutdown(timeout_sec=SHUTDOWN_WAIT_S)
        if on_exit is not None:
            on_exit(node)
        node.destroy_node()
        rclpy.try_shutdown()
