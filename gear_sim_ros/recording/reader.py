"""Reading recordings back, and recovering files cut short (no rclpy).

Every user error (missing, truncated, corrupt file; no expected topic; an
unknown topic name) raises :class:`RecordingError` with one line naming the
file and what is wrong.
"""

from __future__ import annotations

import os
from collections.abc import Collection, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from .errors import RecordingError

MAGIC = b"\x89MCAP0\r\n"


@dataclass
class TopicInfo:
    """One topic of a recording: its name, message type and message count."""
    topic: str
    type_name: str
    count: int


def _check_file(path: str | os.PathLike[str]) -> Path:
    p = Path(path)
    if not p.exists():
        raise RecordingError(f"{p}: no such file")
    if p.is_dir():
        mcaps = sorted(p.glob("*.mcap"))
        if not mcaps:
            raise RecordingError(f"{p}: a folder with no .mcap file in it")
        raise RecordingError(f"{p}: a folder; give one of its files, e.g. {mcaps[0]}")
    with open(p, "rb") as f:
        head = f.read(8)
    if head != MAGIC:
        raise RecordingError(f"{p}: not an MCAP file (it does not start with the MCAP magic)")
    return p


def made_by(path: str | os.PathLike[str]) -> str:
    """The MCAP header's library: ``gear_sim_ros 0.3.0`` since 0.3, ``gear_sim_ros``
    before (0.1 and 0.2 wrote no version), else the tool that wrote it."""
    p = _check_file(path)
    try:
        with open(p, "rb") as f:
            return make_reader(f).get_header().library
    except (McapError, ValueError, EOFError, OSError) as e:
        raise RecordingError(f"{p}: cannot read the header ({_why(e)})") from None


def topics(path: str | os.PathLike[str]) -> dict[str, TopicInfo]:
    """Topics of a complete recording, from its summary (fast)."""
    p = _check_file(path)
    try:
        with open(p, "rb") as f:
            summary = make_reader(f).get_summary()
    except (McapError, ValueError, EOFError, OSError) as e:
        raise RecordingError(f"{p}: cannot read the summary ({_why(e)}); if the recorder was "
                             f"killed, run: gear-sim recover {p} FIXED.mcap") from None
    if summary is None:
        raise RecordingError(f"{p}: the file has no summary (it was not finished); run: "
                             f"gear-sim recover {p} FIXED.mcap")
    counts = summary.statistics.channel_message_counts if summary.statistics else {}
    out = {}
    for cid, ch in summary.channels.items():
        schema = summary.schemas.get(ch.schema_id)
        out[ch.topic] = TopicInfo(ch.topic, schema.name if schema else "?",
                                  counts.get(cid, 0))
    return out


def iter_messages(path: str | os.PathLike[str], topic_names: Collection[str] | None = None
                  ) -> Iterator[tuple[str, str, int, int, Any]]:
    """Yield ``(topic, type_name, log_time_ns, publish_time_ns, message)`` in log-time
    order, messages decoded (mcap_ros2: plain Python objects with the message's
    fields, ``uint8[]`` as bytes)."""
    from mcap_ros2.decoder import DecoderFactory
    p = _check_file(path)
    available = topics(p)
    if topic_names is not None:
        unknown = [t for t in topic_names if t not in available]
        if unknown:
            raise RecordingError(f"{p}: no topic {unknown[0]!r} in the recording; it has "
                                 + ", ".join(sorted(available)))
    try:
        with open(p, "rb") as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            for schema, channel, message, decoded in reader.iter_decoded_messages(
                    topics=list(topic_names) if topic_names is not None else None,
                    log_time_order=True):
                assert schema is not None     # else mcap raised DecoderNotFoundError
                yield (channel.topic, schema.name, message.log_time, message.publish_time,
                       decoded)
    except (McapError, ValueError, EOFError) as e:
        raise RecordingError(f"{p}: the file is corrupt ({_why(e)})") from None


def _why(e: Exception) -> str:
    return f"{type(e).__name__}: {e}".splitlines()[0][:200]


def recover(src: str | os.PathLike[str], dst: str | os.PathLike[str],
            overwrite: bool = False) -> dict:
    """Copy every complete message of ``src`` (e.g. a recording whose writer was
    killed) into a valid, finished ``dst``. Returns counts per topic and where
    the source ended. RecordingError, and ``dst`` untouched, when not one
    message can be recovered."""
    p = _check_file(src)
    out = Path(dst)
    if out.is_dir():
        raise RecordingError(f"{out}: a folder; give the name of a new file in it")
    if out.exists() and not overwrite:
        raise RecordingError(f"{out}: the file exists; choose another name")
    if not out.parent.is_dir():
        why = "is not a folder" if out.parent.exists() else "does not exist"
        raise RecordingError(f"{out}: the folder {out.parent} {why}")
    if out.resolve() == p.resolve():
        raise RecordingError(f"{out}: recover into a new file, not the damaged one")
    # written beside dst and renamed at the end, so that a failure (or nothing
    # to recover) neither leaves a half file nor destroys the one --overwrite names
    part = out.with_name(f".{out.name}.partial")
    try:
        counts, reason = _copy_records(p, part)
        if not counts:
            raise RecordingError(f"{p}: nothing to recover, not one complete message "
                                 f"({reason}); {out} was not written")
        part.replace(out)
    except OSError as e:
        raise RecordingError(f"{out}: cannot write ({e.strerror or _why(e)})") from None
    finally:
        part.unlink(missing_ok=True)
    return {"counts": counts, "source_end": reason, "output": str(out)}


def _copy_records(p: Path, out: Path) -> tuple[dict[str, int], str]:
    schemas: dict[int, str] = {}
    channels: dict[int, str] = {}
    counts: dict[str, int] = {}
    reason = "end of file"
    with open(p, "rb") as f, open(out, "wb") as g:
        w = Writer(g, compression=CompressionType.ZSTD)
        w.start(profile="ros2", library="gear_sim_ros recover")
        schema_map: dict[int, int] = {}
        channel_map: dict[int, int] = {}
        try:
            for rec in StreamReader(f, validate_crcs=True).records:
                if isinstance(rec, Schema) and rec.id not in schema_map:
                    schema_map[rec.id] = w.register_schema(rec.name, rec.encoding, rec.data)
                    schemas[rec.id] = rec.name
                elif isinstance(rec, Channel) and rec.id not in channel_map:
                    channel_map[rec.id] = w.register_channel(
                        rec.topic, rec.message_encoding, schema_map.get(rec.schema_id, 0),
                        dict(rec.metadata))
                    channels[rec.id] = rec.topic
                elif isinstance(rec, Message) and rec.channel_id in channel_map:
                    w.add_message(channel_map[rec.channel_id], rec.log_time, rec.data,
                                  rec.publish_time, rec.sequence)
                    topic = channels[rec.channel_id]
                    counts[topic] = counts.get(topic, 0) + 1
        except (McapError, ValueError, EOFError, OSError) as e:
            reason = f"stopped at damaged data ({_why(e)})"
        w.finish()
    return counts, reason
