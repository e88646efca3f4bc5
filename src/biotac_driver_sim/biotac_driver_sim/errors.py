"""The exception hierarchy of the simulator library.

Every error a caller can provoke with bad input is a :class:`SimulatorError`, a
``ValueError``, so the node can catch one type, refuse the request with the message and
stay up.
"""


class SimulatorError(ValueError):
    """Base class of every error raised for invalid input or state."""


class ObjectLibraryError(SimulatorError):
    """An object library file is missing, malformed or violates the schema."""


class UnknownObjectError(SimulatorError, KeyError):
    """An object name is not in the library.

    Also a ``KeyError`` so the library behaves as a normal mapping (``in``, ``get``).
    """

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class ConfigError(SimulatorError):
    """A synthesis or scheduler setting is out of range or of the wrong type."""

