"""The progress bar of a sweep's runs on stderr."""

from __future__ import annotations

import sys
import time


class Progress:
    """A one-line progress bar on stderr; silent when stderr is not a terminal or when quiet."""

    def __init__(self, total: int, quiet: bool = False, stream=None, label: str = "sweep"):
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = not quiet and total > 0 and getattr(self.stream, "isatty", lambda: False)()
        self.total, self.label, self.start = total, label, time.perf_counter()

    def __call__(self, done: int, total: int | None = None) -> None:
        if not self.enabled:
            return
        total = total or self.total
        width = 30
        filled = int(width * done / total) if total else width
        elapsed = time.perf_counter() - self.start
        eta = f", {elapsed / done * (total - done):.0f} s left" if 0 < done < total else ""
        self.stream.write(f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] {done}/{total} runs, "
                          f"{elapsed:.1f} s{eta}   ")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()
