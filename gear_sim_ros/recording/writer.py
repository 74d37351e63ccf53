"""MCAP files that rosbag2, Foxglove and rosbags accept.

Profile ``ros2``; schemas ``ros2msg`` with full nested definitions; ``cdr``
messages (serialised by the caller, e.g. ``rclpy.serialization``); zstd (or
lz4) chunks; ``offered_qos_profiles`` on every channel in rosbag2 Jazzy's
YAML form. ``log_time`` is when the message was recorded, ``publish_time``
when it was sent, as rosbag2 sets them.

The file is flushed to the operating system every ``flush_s`` seconds, so
after a hard kill every chunk completed before the last flush is on disk and
:func:`gear_sim_ros.recording.reader.recover` can rebuild a valid file.
"""

from __future__ import annotations

import os
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Protocol, cast

from mcap.writer import CompressionType, Writer

from .. import __version__
from .. import parameters as P
from ..topics import QoS
from .errors import RecordingError
from .schema import full_definition

INFINITE = {"sec": 9223372036, "nsec": 854775807}


class OutputStream(Protocol):
    """What the writer needs of the binary file it writes into: a file opened ``"wb"``,
    or the ``stream`` given to it (a dataset case's hashing file)."""

    def write(self, b: bytes, /) -> int:
        """Write bytes; return how many."""
        ...

    def tell(self) -> int:
        """The position: the bytes written so far."""
        ...

    def flush(self) -> None:
        """Hand what is buffered to the operating system."""
        ...

    def close(self) -> None:
        """Close the stream."""
        ...


def schema_text(type_name: str) -> str:
    """The ``ros2msg`` schema of a type: the shipped text of the simulator's types (a
    dataset worker needs no ROS share folder; a test holds it equal to an install's),
    else read from the installed .msg files."""
    from .encode import DEFINITIONS
    return DEFINITIONS.get(type_name) or full_definition(type_name)


def qos_profile(history: str = "keep_last", depth: int = 10, reliability: str = "reliable",
                durability: str = "volatile", deadline: Mapping[str, int] | None = None,
                lifespan: Mapping[str, int] | None = None, liveliness: str = "automatic",
                liveliness_lease_duration: Mapping[str, int] | None = None,
                avoid_ros_namespace_conventions: bool = False) -> dict:
    """One publisher's QoS as rosbag2 Jazzy writes it, every field present
    (durations as ``{sec, nsec}``; None: infinite)."""
    return {"history": history, "depth": int(depth), "reliability": reliability,
            "durability": durability, "deadline": dict(deadline or INFINITE),
            "lifespan": dict(lifespan or INFINITE), "liveliness": liveliness,
            "liveliness_lease_duration": dict(liveliness_lease_duration or INFINITE),
            "avoid_ros_namespace_conventions": bool(avoid_ros_namespace_conventions)}


def offered_qos(q: QoS) -> str:
    """``offered_qos_profiles`` of a publisher with the registry's QoS ``q``."""
    return qos_yaml(qos_profile(history=q.history, depth=q.depth, reliability=q.reliability,
                                durability=q.durability))


def qos_yaml(*profiles: dict) -> str:
    """``offered_qos_profiles`` text for the given profiles (default: one default profile)."""
    import yaml
    return yaml.safe_dump(list(profiles) or [qos_profile()], sort_keys=False).strip()


@dataclass
class _Channel:
    topic: str
    type_name: str
    qos: str
    id: int = -1


#: the chunk compressions the mcap library offers (zstd at its library's level 3), by
#: the names of the parameter tables
COMPRESSIONS = {name: CompressionType[name.upper()] for name in P.COMPRESSIONS}


class McapWriter:
    """Writes one recording, optionally split into numbered files.

    ``path`` ``run.mcap`` gives ``run.mcap`` (or ``run_0000.mcap``,
    ``run_0001.mcap``... when splitting by ``split_bytes`` or
    ``split_seconds`` of log time). An existing file is refused unless
    ``overwrite``. ``stream``: write into this binary file object instead (one
    file, named ``path`` in messages; the writer closes it); a dataset case hashes
    what it writes that way.
    """

    def __init__(self, path: str | os.PathLike[str], *, overwrite: bool = False,
                 compression: str = "zstd", chunk_size: int = 1 << 20, split_bytes: int = 0,
                 split_seconds: float = 0.0, flush_s: float = 1.0,
                 stream: OutputStream | None = None) -> None:
        self.path = Path(path)
        if self.path.suffix != ".mcap":
            raise RecordingError(f"{self.path}: the output file must end in .mcap")
        comp = COMPRESSIONS.get(compression)
        if comp is None:
            raise RecordingError(f"compression = {compression!r} is not allowed: "
                                 + ", ".join(COMPRESSIONS))
        if split_bytes < 0 or split_seconds < 0:
            raise RecordingError("split sizes must be >= 0 (0: no split)")
        if stream is not None and (split_bytes or split_seconds):
            raise RecordingError("a writer into a stream does not split")
        self.overwrite = overwrite
        self.compression = comp
        self.chunk_size = chunk_size
        self.split_bytes = split_bytes
        self.split_seconds = split_seconds
        self.flush_s = flush_s
        self.split = bool(split_bytes or split_seconds)
        self.files: list[Path] = []
        self.channels: dict[str, _Channel] = {}
        self.counts: dict[str, int] = {}
        self._writer: Writer | None = None
        self._stream: OutputStream | None = None
        self._file_start_ns: int | None = None
        self._last_flush = time.monotonic()
        self._schema_ids: dict[str, int] = {}
        self._seq: dict[str, int] = {}
        self._given_stream = stream
        self._metadata: list[tuple[str, dict[str, str]]] = []
        if not self.split and stream is None:
            self._check_free(self.path)

    def _check_free(self, p: Path) -> None:
        if p.is_dir():
            raise RecordingError(f"{p}: a folder; the output must be a .mcap file")
        if p.exists() and not self.overwrite:
            raise RecordingError(f"{p}: the file exists; choose another name or allow "
                                 "overwriting (recorder: -p overwrite:=true)")
        if not p.parent.is_dir():
            what = "is not a folder" if p.parent.exists() else "does not exist"
            raise RecordingError(f"{p}: the folder {p.parent} {what}")

    def open(self) -> None:
        """Create the (first) file now, so that an unwritable output is an error
        before anything runs rather than at the first message."""
        if self._writer is None:
            self._open(time.time_ns())

    def _next_path(self) -> Path:
        if not self.split:
            return self.path
        return self.path.with_name(f"{self.path.stem}_{len(self.files):04d}.mcap")

    def _open(self, log_time_ns: int) -> None:
        p = self._next_path()
        if self._given_stream is not None:
            self._stream, self._given_stream = self._given_stream, None
        else:
            self._check_free(p)
            try:
                self._stream = open(p, "wb")  # noqa: SIM115 (closed by _close_file)
            except OSError as e:
                raise RecordingError(f"{p}: cannot open for writing ({e.strerror})") \
                    from None
        try:
            self._start_file()
        except OSError as e:
            raise RecordingError(f"{p}: cannot write ({e.strerror})") from None
        self.files.append(p)
        self._file_start_ns = log_time_ns

    def _start_file(self) -> None:
        assert self._stream is not None           # _open opened it
        # mcap's Writer only writes, tells, flushes and closes its output (what
        # OutputStream has), though it annotates it as a whole IO
        self._writer = Writer(cast(IO[bytes], self._stream), chunk_size=self.chunk_size,
                              compression=self.compression)
        self._writer.start(profile="ros2", library=f"gear_sim_ros {__version__}")
        self._schema_ids = {}
        for ch in self.channels.values():
            self._register(ch)
        for name, data in self._metadata:
            self._writer.add_metadata(name, data)

    def _register(self, ch: _Channel) -> None:
        assert self._writer is not None
        sid = self._schema_ids.get(ch.type_name)
        if sid is None:
            sid = self._writer.register_schema(
                name=ch.type_name, encoding="ros2msg",
                data=schema_text(ch.type_name).encode())
            self._schema_ids[ch.type_name] = sid
        ch.id = self._writer.register_channel(
            topic=ch.topic, message_encoding="cdr", schema_id=sid,
            metadata={"offered_qos_profiles": ch.qos})

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """A metadata record (name, string to string), in every file of the recording."""
        self._metadata.append((name, dict(data)))
        if self._writer is not None:
            self._writer.add_metadata(name, dict(data))

    def add_channel(self, topic: str, type_name: str, qos: str | None = None) -> None:
        """Declare a topic (``pkg/msg/Type``) before writing its messages."""
        if topic in self.channels:
            return
        schema_text(type_name)                # fail early on an unknown type
        ch = _Channel(topic, type_name, qos or qos_yaml())
        self.channels[topic] = ch
        self.counts[topic] = 0
        self._seq[topic] = 0
        if self._writer is not None:
            self._register(ch)

    def write(self, topic: str, data: bytes, log_time_ns: int,
              publish_time_ns: int | None = None) -> None:
        """Write one serialised message of ``topic`` (declared with :meth:`add_channel`),
        recorded at ``log_time_ns`` and sent at ``publish_time_ns`` (default: the same)."""
        if self._writer is None:
            self._open(log_time_ns)
        elif self.split and self._should_split(log_time_ns):
            self._close_file()
            self._open(log_time_ns)
        assert self._writer is not None and self._stream is not None   # _open made them
        ch = self.channels[topic]
        try:
            self._writer.add_message(channel_id=ch.id, log_time=int(log_time_ns), data=data,
                                     publish_time=int(publish_time_ns if publish_time_ns
                                                      is not None else log_time_ns),
                                     sequence=self._seq[topic])
            now = time.monotonic()
            if now - self._last_flush >= self.flush_s:
                self._stream.flush()
                self._last_flush = now
        except OSError as e:        # e.g. the disk is full
            raise RecordingError(f"{self.files[-1]}: cannot write ({e.strerror})") from None
        self._seq[topic] += 1
        self.counts[topic] += 1

    def _should_split(self, log_time_ns: int) -> bool:
        assert self._stream is not None and self._file_start_ns is not None   # a file is open
        if self.split_seconds and log_time_ns - self._file_start_ns >= self.split_seconds * 1e9:
            return True
        return bool(self.split_bytes and self._stream.tell() >= self.split_bytes)

    def _close_file(self) -> None:
        if self._writer is not None:
            writer, self._writer = self._writer, None
            assert self._stream is not None       # open along with the writer
            try:
                writer.finish()
            finally:
                self._stream.close()

    def close(self) -> None:
        """Finish the file(s): summary, footer. Safe to call twice."""
        self._close_file()

    @property
    def total(self) -> int:
        return sum(self.counts.values())
