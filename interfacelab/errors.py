"""Exceptions raised for bad input.

Every error a user can cause (a bad file, a bad option value) is raised as an
:class:`InputError` whose message is one line that names the file, dataset or
parameter and says what is wrong, e.g. ``"`kt` must be > 0; got -1.0"``.  The
command-line layer prints that line on stderr and exits with a non-zero code,
without a traceback.  The checks that raise it for option values are in
:mod:`interfacelab.validation`.
"""


class InterfacelabError(Exception):
    """Base class of all errors raised deliberately by interfacelab."""


class InputError(InterfacelabError, ValueError):
    """Bad input: a file, dataset, array or parameter that cannot be used.

    Parameters
    ----------
    message : str
        One line naming the offending input and the problem.
    option : str, optional
        Name of the parameter (``"kt"``); the CLI shows it as ``--kt``.
    """

    def __init__(self, message: str, *, option: str | None = None):
        super().__init__(message)
        self.option = option


class DiskFullError(InputError):
    """A write failed, or would fail, for lack of disk space or a file-size limit."""
