"""The one exception type the library raises for bad input.

Every reader, writer and algorithm that rejects what it was given raises
:class:`SnapwrightError`; the command line turns it into one line on stderr and
exit status 2.  Carrying the offending input (usually a path) separately lets
the message always name it.
"""

from __future__ import annotations

import os


class SnapwrightError(Exception):
    """Bad input: a file, a parameter or a model that cannot be used.

    ``source`` names the input (a path or a parameter name); ``reason`` says
    what is wrong with it in words a user understands.
    """

    def __init__(self, reason: str, source: str | os.PathLike | None = None):
        self.reason = reason
        self.source = None if source is None else os.fspath(source)
        super().__init__(f"{self.source}: {reason}" if self.source else reason)

    def with_source(self, source: str | os.PathLike) -> "SnapwrightError":
        """The same error naming ``source`` when it named nothing yet."""
        if self.source is not None:
            return self
        return SnapwrightError(self.reason, source)
