"""Errors of the experiment runner; all are ValueErrors whose message names the problem."""


class ExperimentError(ValueError):
    """Base class of every error the experiments raise for bad input or state."""


class UnknownExperimentError(ExperimentError):
    """An experiment name that is not one of the registered runs."""


class DatasetMissingError(ExperimentError):
    """The real BioTac dataset is not where the run looks for it."""


class ProtocolError(ExperimentError):
    """A protocol asks for more trials, objects or repetitions than the data allow."""
