"""The table convention: typed numeric streams in ``sensor_msgs/PointCloud2``.

ROS 2 has no stamped array type, so every numeric stream of gear_sim_ros
(vibration blocks, ground truth, operating condition, indicators) is a
PointCloud2 used as what it is underneath: a stamped, self-describing table.

* ``height = 1``, ``width`` = rows (samples in the block);
* one ``PointField`` per column (``count = 1``), named for what it holds,
  unit in the topic registry (:mod:`gear_sim_ros.topics`; accelerations float32
  in m/s^2, like a DAQ);
* ``header.stamp`` = time of the first row; for sample streams the stamps of
  consecutive blocks advance by exactly ``width / sample_rate``, so the rate
  is recoverable and a gap is detectable from the stamps alone
  (:func:`stamp_ns`; :class:`~gear_sim_ros.analysis.gaps.GapDetector`).

:func:`read_table` turns such a message into a numpy structured array; it
needs nothing from ROS (it reads rclpy messages and messages decoded from an
MCAP file alike), so a user's algorithm needs nothing else from this project.
This module does not import rclpy.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .errors import GearSimError
from .topics import ACC_COLUMNS

__all__ = ["ACC_COLUMNS", "TableError", "layout", "pack", "read_columns", "read_table",
           "stamp_ns", "stamp_to_ns"]

# sensor_msgs/PointField datatype constants
INT8, UINT8, INT16, UINT16, INT32, UINT32, FLOAT32, FLOAT64 = range(1, 9)
_TO_NUMPY = {INT8: "i1", UINT8: "u1", INT16: "i2", UINT16: "u2", INT32: "i4",
             UINT32: "u4", FLOAT32: "f4", FLOAT64: "f8"}
_FROM_NUMPY = {np.dtype(v).str[1:]: k for k, v in _TO_NUMPY.items()}


class TableError(GearSimError, ValueError):
    """A message does not follow the table convention (a ValueError too, as before)."""


def layout(columns: dict) -> tuple[list[tuple[str, int, int]], np.dtype]:
    """Fields ``[(name, offset, datatype)]`` and the packed row dtype for columns.

    ``columns`` maps names to 1-D arrays (or to numpy dtypes).
    """
    fields, names, formats, offset = [], [], [], 0
    for name, col in columns.items():
        dt = np.dtype(col if isinstance(col, (np.dtype, type, str)) else np.asarray(col).dtype)
        code = _FROM_NUMPY.get(dt.str[1:])
        if code is None:
            raise TableError(f"column {name!r}: dtype {dt} has no PointField type")
        fields.append((name, offset, code))
        names.append(name)
        formats.append(dt.newbyteorder("<"))
        offset += dt.itemsize
    return fields, np.dtype({"names": names, "formats": formats,
                             "offsets": [f[1] for f in fields], "itemsize": offset})


def pack(columns: dict) -> tuple[list[tuple[str, int, int]], int, int, bytes]:
    """Pack equal-length columns little-endian: (fields, point_step, rows, data)."""
    fields, dtype = layout(columns)
    lengths = {len(np.atleast_1d(v)) for v in columns.values()}
    if len(lengths) != 1:
        raise TableError(f"columns have different lengths: {sorted(lengths)}")
    rows = lengths.pop()
    arr = np.empty(rows, dtype=dtype)
    for name, col in columns.items():
        arr[name] = col
    return fields, dtype.itemsize, rows, arr.tobytes()


def read_table(msg: Any) -> np.ndarray:
    """A table-convention message as a numpy structured array (one row per sample).

    Works on any object with PointCloud2's fields (rclpy message, MCAP-decoded
    message). ``arr["pinion_y"]`` is then the column; ``arr.dtype.names`` the
    column names.
    """
    try:
        fields, step, width, height = msg.fields, msg.point_step, msg.width, msg.height
        data = msg.data
    except AttributeError as e:
        raise TableError(f"not a PointCloud2-like message: {e}") from None
    order = ">" if getattr(msg, "is_bigendian", False) else "<"
    names, formats, offsets = [], [], []
    for f in fields:
        if f.datatype not in _TO_NUMPY:
            raise TableError(f"field {f.name!r}: unknown PointField datatype {f.datatype}")
        if getattr(f, "count", 1) not in (0, 1):
            raise TableError(f"field {f.name!r}: count {f.count}; the table convention uses 1")
        names.append(f.name)
        formats.append(order + _TO_NUMPY[f.datatype])
        offsets.append(f.offset)
    dtype = np.dtype({"names": names, "formats": formats, "offsets": offsets,
                      "itemsize": step})
    rows = width * max(height, 1)
    buf = data if isinstance(data, (bytes, bytearray, memoryview)) else bytes(data)
    if len(buf) < rows * step:
        raise TableError(f"data holds {len(buf)} bytes, {rows} rows of {step} need "
                         f"{rows * step}")
    return np.frombuffer(buf, dtype=dtype, count=rows)


def read_columns(msg: Any) -> dict[str, np.ndarray]:
    """A table-convention message as a dict of float64 (or integer) column arrays."""
    arr = read_table(msg)
    assert arr.dtype.names is not None        # read_table's dtype is structured
    return {n: np.array(arr[n]) for n in arr.dtype.names}


def stamp_ns(sample_index: int, sample_rate: float) -> int:
    """Stamp [ns] of a sample, computed from its index so stamps never drift."""
    return int(round(sample_index * 1e9 / sample_rate))


def stamp_to_ns(stamp: Any) -> int:
    """``builtin_interfaces/Time`` (or anything with sec, nanosec) to integer ns."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)
