"""The one error the log layer raises: a log that cannot be written or read, in one line."""

from fggrl.errors import FggrlError


class LogError(FggrlError):
    """A log file that is missing, damaged, foreign, or cannot be written; the message names the file."""

    exit_code = 1
