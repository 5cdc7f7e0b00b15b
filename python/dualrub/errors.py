"""Exceptions of dualrub.

Every error raised by the library carries the message the command-line tool
prints for the same input (``dualrub: error: <message>``), naming the
offending key, option or value.
"""

__all__ = ["DualrubError", "InvalidInput", "RunError"]


class DualrubError(Exception):
    """Base class of every dualrub error."""


class InvalidInput(DualrubError, ValueError):
    """Bad input: an unknown or invalid rotor parameter, an option outside
    its range, an unusable uncertain-parameter specification (the CLI's
    usage and validation errors)."""


class RunError(DualrubError, RuntimeError):
    """A run that failed: a sweep that did not reach its end speed, a
    polar-interpolation or checkpoint problem, an output that could not be
    written."""
