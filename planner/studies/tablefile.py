"""A study's table on disk (:func:`write_table`, :func:`read_table`): column
name -> list, as CSV (floats by repr, read back bit-identical) or Parquet
(the ``studies`` extra, pyarrow)."""

from __future__ import annotations

import csv
import io
import math
from typing import Any, BinaryIO
import os


def write_table(columns: dict, fh: BinaryIO, fmt: str) -> None:
    """Write a table (column name -> list) to a binary file.

    ``fmt`` ``csv``: a header and one line per row, floats by repr (read
    back bit-identical), NaN as an empty field, text quoted as needed.
    ``parquet``: float64 and string columns (needs pyarrow, the
    ``studies`` extra).
    """
    if fmt == "parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq
        kinds = {float: pa.float64(), int: pa.int64()}
        arrays = {k: pa.array(v, type=kinds.get(type(v[0]) if v else str, pa.string()))
                  for k, v in columns.items()}
        pq.write_table(pa.table(arrays), fh)
        return
    text = io.TextIOWrapper(fh, encoding="utf-8", newline="")
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(list(columns))
    for row in zip(*columns.values()):
        writer.writerow(["" if isinstance(x, float) and math.isnan(x) else
                         repr(x) if isinstance(x, float) else x for x in row])
    text.flush()
    text.detach()


def read_table(path: str | os.PathLike) -> dict:
    """Read a table written by :func:`write_table` (CSV or Parquet, by the
    file's suffix): column name -> list (floats as float, NaN for empty)."""
    if str(path).endswith(".parquet"):
        import pyarrow.parquet as pq
        return pq.read_table(path).to_pydict()
    with open(path, encoding="utf-8", newline="") as fh:
        lines = list(csv.reader(fh))
    head, body = lines[0], lines[1:]
    out: dict[str, list[Any]] = {}
    for k, name in enumerate(head):
        values = [r[k] for r in body]
        try:
            out[name] = [math.nan if v == "" else float(v) for v in values]
        except ValueError:
            out[name] = values
    for name in ("case", "status", "reason", "binding", "blocking"):
        if name in out:
            out[name] = [r[head.index(name)] for r in body]
    return out


def table_format(path: str) -> str:
    """``parquet`` for a ``.parquet`` path, else ``csv``."""
    return "parquet" if str(path).lower().endswith(".parquet") else "csv"
