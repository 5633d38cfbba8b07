"""Errors the package raises on bad input.

Every error that a user can cause (a missing or malformed file, a bad parameter) is a `DiffslamError`
whose message names the file or key and the problem. The command line turns them into one-line messages
and a non-zero exit instead of tracebacks.
"""


class DiffslamError(Exception):
    """Base class of the errors caused by bad input; the message is meant for the user."""


class ParamsError(DiffslamError, ValueError):
    """A parameter file or a parameter value is wrong (unknown key, wrong type, out of range)."""


class DataError(DiffslamError, ValueError):
    """A data file is missing, truncated, of the wrong shape or dtype, or holds NaN/inf or no points."""


class OutputError(DiffslamError, OSError):
    """An output cannot be written: a full disk, a read-only folder, a folder where a file should go."""
