"""Exceptions of the texture_features library, all ValueError subclasses.

Callers (the node, the command line) catch one family and report the message,
which always names what was wrong and where (file, line, trial).
"""


class TextureFeaturesError(ValueError):
    """Base class of every error raised for bad input by this package."""


class WindowError(TextureFeaturesError):
    """A trial window has the wrong shape, is empty or holds non-finite values."""


class ConfigError(TextureFeaturesError):
    """A descriptor or assembler configuration is invalid."""


class SourceFormatError(TextureFeaturesError):
    """An input file (npz, CSV, bag) does not have the expected layout."""


class TrialEventError(TextureFeaturesError):
    """A trial start/end event is malformed (unknown finger, negative stamp, ...)."""
