"""A sweep's table written as its runs finish and read back to resume (:class:`CsvTable`), and the
Ctrl-C that leaves it whole (:class:`SweepInterrupted`)."""

from __future__ import annotations

import contextlib
import csv
import io
import os
import signal
import threading
from pathlib import Path
from types import TracebackType
from typing import Any, Callable, Iterable, Iterator, Sequence

from ..scenarios import ScenarioError


class SweepInterrupted(KeyboardInterrupt):
    """A Ctrl-C during runs written to a table: `done` of the `total` runs are in `path` (whole rows), and
    ``--resume`` (``resume=True``) runs the rest."""

    def __init__(self, done: int, total: int, path: Path) -> None:
        super().__init__(f"interrupted after {done} of {total} runs; table: {path} (resume with --resume)")
        self.done, self.total, self.path = done, total, path


@contextlib.contextmanager
def _ctrl_c_held() -> Iterator[None]:
    """Hold a Ctrl-C (SIGINT) off until the block ends, then raise it, so that a table's rows are written and
    counted whole. Only in the main thread under Python's own handler; elsewhere the block runs as it is."""
    if (threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGINT) is not signal.default_int_handler):
        yield
        return
    caught: list[int] = []
    signal.signal(signal.SIGINT, lambda signum, _frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
        if caught:
            raise KeyboardInterrupt


class CsvTable:
    """A CSV table written as its rows arrive, so that runs that have finished are never lost.

    Opening it writes the header, before any run, over any file there. With `resume` an existing file is read
    instead and appended to: its header must be `header` and row i's `key` columns must read `keys[i]` (the
    expected text, one list for every row of the complete table), else a ScenarioError names the file and the
    first difference; an incomplete last line (a process killed while writing) is dropped. :attr:`done` holds
    the rows read, as ``parse(i, {column: text})`` (a ValueError from it is a ScenarioError naming the file and
    the row). :meth:`append` writes rows in one write and flushes them with Ctrl-C held off, so the file holds
    whole lines and :attr:`rows` counts them. As a context manager it closes the file, and a KeyboardInterrupt
    inside is raised as :class:`SweepInterrupted`.
    """

    def __init__(self, path: str | Path, header: Sequence[str], key: Sequence[str], keys: Sequence[Sequence[str]],
                 resume: bool = False, parse: Callable[[int, dict[str, str]], Any] | None = None,
                 lineterminator: str = "\n") -> None:
        self.path, self.header, self.total = Path(path), list(header), len(keys)
        self.lineterminator = lineterminator
        self.done: list[Any] = []  # as parse returns them
        appending = resume and self.path.exists() and self._read(list(key), keys, parse)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file = open(self.path, "a" if appending else "w", newline="", encoding="utf-8")
        except OSError as exc:
            raise ScenarioError(f"table {str(self.path)!r}: cannot be written: {exc.strerror or exc}") from None
        self.rows = len(self.done)
        if not appending:
            self._write([self.header])

    def _read(self, key: list[str], keys: Sequence[Sequence[str]],
              parse: Callable[[int, dict[str, str]], Any] | None) -> bool:
        """Check and read the file (see the class); False when it holds no whole line (start it again)."""
        where = f"--resume: {self.path}"
        try:
            data = self.path.read_bytes()
            whole = data.rfind(b"\n") + 1
            lines = list(csv.reader(io.StringIO(data[:whole].decode("utf-8"), newline="")))
        except (OSError, UnicodeDecodeError, csv.Error) as exc:
            raise ScenarioError(f"{where}: cannot be read as a CSV table: {getattr(exc, 'strerror', None) or exc}") \
                from None
        if not lines:
            return False
        head, *body = lines
        if head != self.header:
            raise ScenarioError(f"{where}: {_first_difference(head, self.header)}; the table is from another sweep")
        where_key = [self.header.index(k) for k in key]
        for i, (cells, want) in enumerate(zip(body, keys)):
            if len(cells) != len(self.header):
                raise ScenarioError(f"{where}: row {i + 1} has {len(cells)} cells for {len(self.header)} columns")
            diff = [(k, cells[j], w) for k, j, w in zip(key, where_key, want) if cells[j] != w]
            if diff:
                k, got, w = diff[0]
                more = f" (and {len(diff) - 1} more columns differ)" if len(diff) > 1 else ""
                raise ScenarioError(f"{where}: row {i + 1} has {k} = {got} where this sweep's run {i + 1} has "
                                    f"{k} = {w}{more}; the table is from another grid")
        if len(body) > len(keys):
            raise ScenarioError(f"{where}: {len(body)} rows, more than this sweep's {len(keys)} runs; "
                                f"the table is from another grid")
        for i, cells in enumerate(body):
            row = dict(zip(self.header, cells))
            try:
                self.done.append(row if parse is None else parse(i, row))
            except ValueError as exc:
                raise ScenarioError(f"{where}: row {i + 1}: {exc}") from None
        if whole < len(data):
            os.truncate(self.path, whole)
        return True

    def _write(self, rows: Iterable[Sequence[str]]) -> None:
        text = io.StringIO()
        csv.writer(text, lineterminator=self.lineterminator).writerows(rows)
        self._file.write(text.getvalue())
        self._file.flush()

    def append(self, rows: Iterable[Sequence[str]]) -> None:
        """Write `rows` (each the text of every column, in order) and flush them: whole lines, even on Ctrl-C."""
        rows = list(rows)
        with _ctrl_c_held():
            self._write(rows)
            self.rows += len(rows)

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> "CsvTable":
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
        if isinstance(exc, KeyboardInterrupt) and not isinstance(exc, SweepInterrupted):
            raise SweepInterrupted(self.rows, self.total, self.path) from None


def _first_difference(got: list[str], want: list[str]) -> str:
    """Where a table's header departs from the expected one, in words."""
    if not got:
        return "its first line is empty"
    i = next((i for i, (a, b) in enumerate(zip(got, want)) if a != b), min(len(got), len(want)))
    if i < len(got) and i < len(want):
        return f"column {i + 1} is {got[i]!r} where this sweep's is {want[i]!r}"
    if i < len(want):
        return f"its columns end after {got[-1]!r} where this sweep's go on with {want[i]!r}"
    return f"column {i + 1} {got[i]!r} is not one of this sweep's {len(want)} columns"
