"""The library's CSV tables as columns: a dict of numpy arrays, and a pandas DataFrame on request.

Each column keeps the values the command line writes: integers as ``int64``, numbers as
``float64`` (an empty cell, a value that does not apply to a frame, is NaN), true/false as
``bool`` (as an ``object`` array with ``None`` where a cell is empty), text as ``object``.
"""

from __future__ import annotations

import csv
import io
from typing import Dict, List

import numpy as np

Columns = Dict[str, np.ndarray]

_BOOLS = {"true": True, "false": False}


def _is_int(v: str) -> bool:
    if v[:1] in "+-":
        v = v[1:]
    return v.isdigit()


def _is_float(v: str) -> bool:
    try:
        float(v)
    except ValueError:
        return False
    return True


def _column(values: List[str]) -> np.ndarray:
    present = [v for v in values if v != ""]
    if not values:
        return np.array([], dtype=np.float64)
    if present and all(v in _BOOLS for v in present):
        if len(present) == len(values):
            return np.array([_BOOLS[v] for v in values], dtype=bool)
        return np.array([_BOOLS.get(v) for v in values], dtype=object)
    if present and len(present) == len(values) and all(_is_int(v) for v in values):
        return np.array([int(v) for v in values], dtype=np.int64)
    if all(_is_float(v) for v in present):
        return np.array([float(v) if v != "" else np.nan for v in values], dtype=np.float64)
    return np.array(values, dtype=object)


def columns_from_csv(text: str) -> Columns:
    """A CSV table (header row first) as one numpy array per column, in the file's order."""
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        return {}
    header, body = rows[0], rows[1:]
    return {name: _column([r[k] for r in body]) for k, name in enumerate(header)}


def dataframe(columns: Columns, what: str):
    """The columns as a pandas DataFrame (pandas must be installed)."""
    try:
        import pandas as pd
    except ImportError as e:  # pandas is optional: say how to get it
        raise ImportError(
            f"{what} as a DataFrame needs pandas (pip install pandas); "
            "the columns are in a dict of numpy arrays without it"
        ) from e
    return pd.DataFrame(columns)


__all__ = ["Columns", "columns_from_csv", "dataframe"]
