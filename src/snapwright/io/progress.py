"""Progress bars for long reads and jobs, on stderr, only when asked for."""

from __future__ import annotations

import sys
from contextlib import contextmanager
from typing import Callable, Iterator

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


@contextmanager
def staged_progress(description: str) -> Iterator[Callable[[str, float], None]]:
    """A percent bar on stderr (when it is a terminal) fed by a ``(stage, fraction)`` callback, the
    form long library calls report in; the stage shows beside the bar."""
    with progress_bar(100, description, enabled=sys.stderr.isatty(), unit="%") as bar:
        done = [0.0]

        def advance(stage: str, fraction: float) -> None:
            bar.update(max(0.0, 100 * fraction - done[0]))
            done[0] = max(done[0], 100 * fraction)
            if hasattr(bar, "set_postfix_str"):
                bar.set_postfix_str(stage)

        yield advance
