"""Errors of the shared plumbing, both ValueErrors, so a node catches them with the rest of
its bad-input errors and answers with the message."""


class MessageLayoutError(ValueError):
    """A message or frame does not have the BioTac layout."""


class MessageTypesError(ValueError):
    """The tactile_interfaces message definitions cannot be found or read."""
