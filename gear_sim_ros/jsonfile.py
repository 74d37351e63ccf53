"""JSON files of the package: one way to write what has no JSON value (base layer).

JSON has no NaN or infinity; every report (``summary.json`` of ``analyze``, the
sweeps', the scores') writes them as ``null``, so any JSON reader takes the files.
"""

from __future__ import annotations

import json
import math
import os
from typing import Any

import numpy as np


def json_ready(obj: Any) -> Any:
    """``obj`` with every non-finite float as None, numpy scalars and arrays as Python
    numbers and lists, tuples as lists (recursively)."""
    if isinstance(obj, dict):
        return {str(k): json_ready(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_ready(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_ready(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj


def write_json(path: str | os.PathLike[str], obj: Any, indent: int | None = 1) -> None:
    """Write ``obj`` (made :func:`json_ready`) as JSON; NaN never reaches the file."""
    with open(path, "w", encoding="utf-8") as f:
        json.dump(json_ready(obj), f, indent=indent, allow_nan=False)
