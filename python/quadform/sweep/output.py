"""A sweep's rows as files and text: CSV (:func:`write_csv`), Parquet (:func:`write_parquet`), both
(:func:`write_table`) and a markdown table (:func:`markdown_table`)."""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path
from typing import Any

from .. import _format
from .cells import _text


def columns(rows: list[dict[str, Any]]) -> list[str]:
    cols: list[str] = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    return cols


def write_csv(rows: list[dict[str, Any]], path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    cols = columns(rows)
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(cols)
        for r in rows:
            w.writerow([_text(r.get(c)) for c in cols])
    return path


def write_parquet(rows: list[dict[str, Any]], path: Path) -> Path | None:
    """Parquet through pyarrow when it is importable (lists written as JSON text); None otherwise."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    cols = columns(rows)
    data = {}
    for c in cols:
        vals = [r.get(c) for r in rows]
        if any(isinstance(v, (list, tuple)) for v in vals):
            vals = [None if v is None else json.dumps(list(v)) if isinstance(v, (list, tuple)) else str(v)
                    for v in vals]
        data[c] = vals
    path.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.table(data), path)
    return path


def csv_path(path: str | Path) -> Path:
    """The CSV of a table name: `path`, or its ``.csv`` sibling when `path` ends ``.parquet``."""
    path = Path(path)
    return path.with_suffix(".csv") if path.suffix == ".parquet" else path


def _parquet_if_named(rows: list[dict[str, Any]], path: Path) -> list[Path]:
    """The Parquet table when `path` ends ``.parquet`` and pyarrow is importable: ``[path]``; else nothing."""
    if path.suffix != ".parquet":
        return []
    if write_parquet(rows, path) is None:
        print(f"sweep: pyarrow is not installed; {path.name} not written (CSV only)", file=sys.stderr)
        return []
    return [path]


def write_table(rows: list[dict[str, Any]], path: str | Path) -> list[Path]:
    """The table as CSV (always: :func:`csv_path`) and as Parquet when `path` ends ``.parquet`` and pyarrow is
    importable. Returns the files written, CSV first."""
    return [write_csv(rows, csv_path(path)), *_parquet_if_named(rows, Path(path))]


def markdown_table(rows: list[dict[str, Any]]) -> str:
    """The rows as a markdown table, a column per key (:func:`columns`), each cell as
    :func:`quadform._format.cell` writes it."""
    cols = columns(rows)
    return _format.markdown_table(cols, ([r.get(c) for c in cols] for r in rows))
