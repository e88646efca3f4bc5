"""The exception hierarchy of the learner library.

Every error a caller can provoke with bad input is a :class:`LearnerError`, a
``ValueError``, so a service handler can catch one type and answer with its message.
"""


class LearnerError(ValueError):
    """Base class of every error raised for invalid input or state."""


class ShapeError(LearnerError):
    """An array has the wrong number of dimensions or the wrong size."""


class NonFiniteError(LearnerError):
    """An input contains NaN or infinity."""


class LabelError(LearnerError):
    """A label is empty, too long, of the wrong type, or not known."""


class ClassCountError(LearnerError):
    """Too few classes (or samples per class) for the requested operation."""


class NameMismatchError(LearnerError):
    """Descriptor names do not match the names the model was built with."""


class SizeLimitError(LearnerError):
    """A request exceeds a configured size limit."""


class PhaseError(LearnerError):
    """The operation is not allowed in the learner's current phase."""


class ConfigError(LearnerError):
    """A configuration value or hyperparameter is out of range."""


class ModelFileError(LearnerError):
    """A saved model is missing, corrupt, tampered with or of an unknown version."""


class UnusableModelError(LearnerError):
    """Training produced a model that is no better than chance or would not load back."""


class CancelledError(LearnerError):
    """A long job (prior training, a recognition) was cancelled by its caller; nothing of it
    was installed."""


class CompiledKernelError(LearnerError):
    """The compiled λ search cannot be loaded (e.g. a damaged file in numba's cache)."""
