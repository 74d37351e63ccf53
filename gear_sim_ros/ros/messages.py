"""Conversions between the plain modules and ROS messages."""

from __future__ import annotations

import array
import struct
from collections.abc import Iterable
from typing import TYPE_CHECKING

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import String

# the condition row is plain (the dataset writer needs it without ROS); here for the nodes
from ..physics.stream import condition_columns  # noqa: F401
from ..table import pack
from ..topics import units_json

if TYPE_CHECKING:
    from rclpy.node import Node

LEVELS = {"OK": DiagnosticStatus.OK, "WARN": DiagnosticStatus.WARN,
          "ERROR": DiagnosticStatus.ERROR, "STALE": DiagnosticStatus.STALE}


def message_class(type_name: str) -> type:
    """The rclpy message class of ``pkg/msg/Type`` (ValueError if not installed)."""
    import importlib
    parts = type_name.split("/")
    if len(parts) != 3 or parts[1] != "msg":
        raise ValueError(f"{type_name!r} is not a message type name (pkg/msg/Type)")
    try:
        return getattr(importlib.import_module(f"{parts[0]}.msg"), parts[2])
    except (ImportError, AttributeError):
        raise ValueError(f"message type {type_name} is not installed") from None


def cdr_stamp_ns(data: bytes) -> int | None:
    """``header.stamp`` [ns] of a serialised message that starts with a std_msgs/Header
    (CDR: 4-byte encapsulation, then int32 sec, uint32 nanosec); None if too short."""
    if len(data) < 12:
        return None
    order = "<" if data[1] & 1 else ">"
    sec, nsec = struct.unpack_from(order + "iI", data, 4)
    return sec * 1_000_000_000 + nsec


def cdr_stamp_and_width(data: bytes) -> tuple[int, int] | None:
    """``(header.stamp [ns], width)`` of a serialised PointCloud2, read from its first
    bytes: what a recorder needs of every block, without deserialising the data."""
    stamp = cdr_stamp_ns(data)
    if stamp is None or len(data) < 16:
        return None
    order = "<" if data[1] & 1 else ">"
    (n,) = struct.unpack_from(order + "I", data, 12)      # frame_id length, with its NUL
    off = 4 + ((8 + 4 + n + 3) & ~3)                      # height: aligned to 4 in the payload
    if len(data) < off + 8:
        return None
    _height, width = struct.unpack_from(order + "II", data, off)
    return stamp, width


def time_msg(ns: int) -> Time:
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def table_msg(columns: dict, stamp_ns: int, frame_id: str) -> PointCloud2:
    """A PointCloud2 in the table convention (see :mod:`gear_sim_ros.table`)."""
    fields, step, rows, data = pack(columns)
    msg = PointCloud2()
    msg.header.stamp = time_msg(stamp_ns)
    msg.header.frame_id = frame_id
    msg.height = 1
    msg.width = rows
    msg.fields = [PointField(name=n, offset=o, datatype=d, count=1) for n, o, d in fields]
    msg.is_bigendian = False
    msg.point_step = step
    msg.row_step = step * rows
    msg.data = array.array("B", data)
    msg.is_dense = True
    return msg


class FloatTable:
    """Table-convention messages of a fixed list of float32 columns: the fast path
    of the sample streams. The fields are built once, and a block is packed by
    one copy of a row-major float32 array (per block, this was a third of the
    simulator node's cost outside the integrator)."""

    def __init__(self, names: Iterable[str]) -> None:
        self.names = tuple(names)
        self.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                       for i, n in enumerate(self.names)]
        self.step = 4 * len(self.names)

    def empty(self, rows: int) -> np.ndarray:
        """A (rows, columns) little-endian float32 array to fill, column k = names[k]."""
        return np.empty((rows, len(self.names)), dtype="<f4")

    def message(self, rows: np.ndarray, stamp_ns: int, frame_id: str) -> PointCloud2:
        if rows.dtype != np.dtype("<f4") or rows.ndim != 2 or \
                rows.shape[1] != len(self.names) or not rows.flags.c_contiguous:
            raise ValueError(f"need a C-contiguous (n, {len(self.names)}) <f4 array, got "
                             f"{rows.dtype} {rows.shape}")
        msg = PointCloud2()
        msg.header.stamp = time_msg(stamp_ns)
        msg.header.frame_id = frame_id
        msg.height = 1
        msg.width = rows.shape[0]
        msg.fields = self.fields
        msg.is_bigendian = False
        msg.point_step = self.step
        msg.row_step = self.step * rows.shape[0]
        data = array.array("B")
        data.frombytes(rows.reshape(-1).view(np.uint8).data)
        msg.data = data
        msg.is_dense = True
        return msg


def units_msg(version: str, sensor_columns: tuple[str, ...] = ()) -> String:
    """The latched ``gearbox/units`` message: :func:`~gear_sim_ros.topics.units_json`."""
    return String(data=units_json(version, sensor_columns))


def status(name: str, hardware_id: str, level: str, message: str, values: dict) -> DiagnosticStatus:
    """A REP 107 DiagnosticStatus; values become KeyValue strings."""
    st = DiagnosticStatus()
    st.level = LEVELS[level]
    st.name = name
    st.message = message
    st.hardware_id = hardware_id
    st.values = [KeyValue(key=k, value=_fmt(v)) for k, v in values.items()]
    return st


def diagnostic_array(node: Node, statuses: Iterable[DiagnosticStatus]) -> DiagnosticArray:
    """A DiagnosticArray of ``statuses`` stamped with the node's clock."""
    arr = DiagnosticArray(status=list(statuses))
    arr.header.stamp = node.get_clock().now().to_msg()
    return arr


def _fmt(v: object) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)
