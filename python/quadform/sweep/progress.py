"""The progress bar of a sweep's runs on stderr (tqdm)."""

from __future__ import annotations

import sys
from typing import TextIO

from tqdm import tqdm


class Progress:
    """A one-line progress bar of runs (tqdm) on stderr; silent when stderr is not a terminal or when quiet.

    Called as ``progress(done, total)``, the callback of :func:`quadform.run_batch` and :func:`run_grid`;
    :meth:`close` ends the line.
    """

    def __init__(self, total: int, quiet: bool = False, stream: TextIO | None = None, label: str = "sweep") -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = not quiet and total > 0 and getattr(self.stream, "isatty", lambda: False)()
        # mininterval=0: every call is drawn (a call is a whole chunk of runs, not a step)
        self._bar = tqdm(total=total, desc=label, unit="runs", file=self.stream, disable=not self.enabled,
                         mininterval=0, bar_format="{desc} {percentage:3.0f}%|{bar:30}| {n_fmt}/{total_fmt} runs "
                                                   "[{elapsed}<{remaining}]")

    def __call__(self, done: int, total: int | None = None) -> None:
        if not self.enabled:
            return
        if total and total != self._bar.total:
            self._bar.total = total
        self._bar.update(done - self._bar.n)

    def close(self) -> None:
        self._bar.close()
