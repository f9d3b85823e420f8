"""Progress bars for long reads and jobs, on stderr, only when asked for."""

from __future__ import annotations

import sys
from contextlib import contextmanager
from typing import Iterator

from tqdm import tqdm


class _Silent:
    def update(self, n: float = 1) -> None:
        pass


@contextmanager
def progress_bar(total: float, description: str, *, enabled: bool, unit: str = "it",
                 minimum: float = 0) -> Iterator["tqdm | _Silent"]:
    """A tqdm bar on stderr when ``enabled`` and ``total`` reaches ``minimum``, else a no-op."""
    if not enabled or total < minimum:
        yield _Silent()
        return
    with tqdm(total=total, desc=description, unit=unit, unit_scale=True, file=sys.stderr,
              dynamic_ncols=True, leave=False) as bar:
        yield bar
