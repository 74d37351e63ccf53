"""The table convention: typed numeric streams in ``sensor_msgs/PointCloud2``.

ROS 2 has no stamped array type, so every numeric stream of gear_sim_ros
(vibration blocks, ground truth, operating condition, indicators) is a
PointCloud2 used as what it is underneath: a stamped, self-describing table.

* ``height = 1``, ``width`` = rows (samples in the block);
* one ``PointField`` per column (``count = 1``), named for what it holds,
  unit in the README (accelerations float32 in m/s^2, like a DAQ);
* ``header.stamp`` = time of the first row; for sample streams the stamps of
  consecutive blocks advance by exactly ``width / sample_rate``, so the rate
  is recoverable and a gap is detectable from the stamps alone
  (:func:`stamp_ns`, :class:`GapDetector`).

:func:`read_table` turns such a message into a numpy structured array; it
needs nothing from ROS (it reads rclpy messages and messages decoded from an
MCAP file alike), so a user's algorithm needs nothing else from this project.
This module does not import rclpy.
"""

from __future__ import annotations

import numpy as np

from .errors import GearSimError

#: the accelerometer columns of the vibration stream (m/s^2): x off the line of
#: action, y along it, z axial, at the pinion's and the gear's bearings
ACC_COLUMNS = ("pinion_x", "pinion_y", "pinion_z", "gear_x", "gear_y", "gear_z")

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


def read_table(msg) -> np.ndarray:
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


def read_columns(msg) -> dict:
    """A table-convention message as a dict of float64 (or integer) column arrays."""
    arr = read_table(msg)
    return {n: np.array(arr[n]) for n in arr.dtype.names}


def stamp_ns(sample_index: int, sample_rate: float) -> int:
    """Stamp [ns] of a sample, computed from its index so stamps never drift."""
    return int(round(sample_index * 1e9 / sample_rate))


def stamp_to_ns(stamp) -> int:
    """``builtin_interfaces/Time`` (or anything with sec, nanosec) to integer ns."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


class GapDetector:
    """Checks that blocks of a sample stream are contiguous, from stamps alone.

    Each block's first-sample stamp must equal the previous block's stamp plus
    its width over the sample rate (to within ``tolerance_ns``). The sample
    rate, when not given, is estimated from the first two blocks and then
    must stay consistent.
    """

    def __init__(self, sample_rate: float | None = None, tolerance_ns: int = 2):
        self.sample_rate = sample_rate
        self.tolerance_ns = tolerance_ns
        self._last = None          # (stamp_ns, width)
        self.gaps = 0
        self.blocks = 0

    def check(self, stamp: int, width: int) -> int:
        """Register a block; returns the number of missing samples (0 when
        contiguous, negative for an overlap or a step back)."""
        missing = 0
        if self._last is not None:
            last_stamp, last_width = self._last
            if self.sample_rate is None:
                dt = stamp - last_stamp
                if dt <= 0:
                    raise TableError("stamps do not increase; cannot estimate the rate")
                self.sample_rate = last_width * 1e9 / dt
            expected = last_stamp + last_width * 1e9 / self.sample_rate
            err = stamp - expected
            if abs(err) > self.tolerance_ns:
                missing = int(round(err * self.sample_rate / 1e9))
                self.gaps += 1
        self._last = (stamp, width)
        self.blocks += 1
        return missing


class StreamAccount:
    """What arrived of a sample stream: blocks, gaps, missing samples, and whether
    the end its producer announced was reached (the recorder's completeness check)."""

    def __init__(self):
        self.gaps = GapDetector()
        self.missing = 0
        self.blocks = 0
        self.first = None           # stamp of the first block, ns
        self.end_ns = None          # end (exclusive) of the last block, ns
        self.announced_end_ns = None

    def condition(self, cols):
        if self.gaps.sample_rate is None and "sample_rate_hz" in cols:
            self.gaps.sample_rate = float(cols["sample_rate_hz"][0])

    def block(self, stamp: int, width: int):
        self.blocks += 1
        if self.first is None:
            self.first = stamp
        m = self.gaps.check(stamp, width)
        if m > 0:
            self.missing += m
        if self.gaps.sample_rate:
            self.end_ns = stamp + int(round(width * 1e9 / self.gaps.sample_rate))

    def end(self, cols):
        fs = float(cols["sample_rate_hz"][0])
        if self.gaps.sample_rate is None:
            self.gaps.sample_rate = fs
        self.announced_end_ns = int(round(float(cols["end_sample_index"][0]) * 1e9 / fs))

    @property
    def lost_tail(self) -> int:
        """Samples announced but not received after the last block."""
        if self.announced_end_ns is None or self.end_ns is None or not self.gaps.sample_rate:
            return 0
        return max(0, int(round((self.announced_end_ns - self.end_ns) * self.gaps.sample_rate
                                / 1e9)))

    @property
    def complete(self) -> bool:
        return self.gaps.gaps == 0 and self.lost_tail == 0

    def describe(self) -> str:
        text = (f"{self.blocks} blocks, {self.gaps.gaps} gap(s) ({self.missing} samples "
                "missing)")
        if self.lost_tail:
            text += f", {self.lost_tail} samples of the announced end missing"
        return text
