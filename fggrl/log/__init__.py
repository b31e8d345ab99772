"""The MCAP log of a run: topics and schemas, the writer, the robust reader, info and CSV export.

See docs/log-topics.md for the topics; fggrl.log.topics is where they are defined.
"""

from fggrl.log.errors import LogError
from fggrl.log.reader import LogContents, read_log
from fggrl.log.writer import LogWriter

__all__ = ["LogContents", "LogError", "LogWriter", "read_log"]
