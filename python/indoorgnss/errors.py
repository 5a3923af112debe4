"""Errors that a user can cause and fix; the CLI prints their message without a traceback."""


class IndoorGnssError(Exception):
    """Base class of every error that is the user's input, not a bug: the message says what to fix."""


class InputFileError(IndoorGnssError, ValueError):
    """A file is missing, unreadable, or its content contradicts what was expected."""


class ConfigurationError(IndoorGnssError, ValueError):
    """A parameter or option has a value outside what the algorithm accepts."""
