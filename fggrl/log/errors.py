"""The errors the log layer raises: a log that cannot be written or read, in one line."""

from fggrl.errors import FggrlError


class LogError(FggrlError):
    """A log file that is missing, cannot be read as a log at all, is foreign, or cannot be written; the message
    names the file (exit 2: the input; a log that can be read but is damaged is check's verdict, exit 1)."""


class NotALogFile(LogError):
    """What was given as a log is no file one can read whole (a folder, a FIFO, a device), an MCAP file
    another program wrote, or a log that holds what a command cannot take (a seed that is not a whole
    number): the user's input, refused at once."""
