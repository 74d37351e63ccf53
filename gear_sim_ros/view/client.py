"""A minimal Foxglove WebSocket client, written from the public protocol
(foxglove/ws-protocol; the SDK 0.30 speaks it as subprotocol ``foxglove.sdk.v1``): it
reads the server's advertisements, subscribes to channels by topic, and collects their
messages. The tests and ``gear-sim bench view`` use it; so may a user's own test of a
layout or a stream. Needs the ``websockets`` package (in the ``view`` extra)."""

from __future__ import annotations

import asyncio
import json
import struct
import time
from collections.abc import Callable
from dataclasses import dataclass, field

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01


@dataclass
class Received:
    channels: dict[str, dict] = field(default_factory=dict)      # topic -> advertisement
    messages: dict[str, list[tuple[int, bytes]]] = field(default_factory=dict)
    server_info: dict = field(default_factory=dict)

    def json(self, topic: str) -> list[dict]:
        return [json.loads(p) for _, p in self.messages.get(topic, [])]


async def _collect(url: str, topics: list[str] | None, seconds: float,
                   until: Callable[[Received], bool] | None,
                   read_delay_s: float) -> Received:
    import websockets
    from websockets.typing import Subprotocol
    out = Received()
    sub_of: dict[int, str] = {}
    async with websockets.connect(url, subprotocols=[Subprotocol(SUBPROTOCOL)], max_size=None,
                                  open_timeout=20) as ws:
        end = time.monotonic() + seconds
        next_id = 1
        while time.monotonic() < end:
            try:
                frame = await asyncio.wait_for(
                    ws.recv(), timeout=min(0.5, max(0.05, end - time.monotonic())))
            except asyncio.TimeoutError:
                if until is not None and until(out):
                    break
                continue
            except websockets.ConnectionClosed:
                break                              # the server stopped
            if isinstance(frame, str):
                msg = json.loads(frame)
                if msg.get("op") == "serverInfo":
                    out.server_info = msg
                elif msg.get("op") == "advertise":
                    subs = []
                    for ch in msg["channels"]:
                        out.channels[ch["topic"]] = ch
                        if topics is None or ch["topic"] in topics:
                            subs.append({"id": next_id, "channelId": ch["id"]})
                            sub_of[next_id] = ch["topic"]
                            next_id += 1
                    if subs:
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                continue
            if frame[0] == MESSAGE_DATA:
                sub, t_ns = struct.unpack_from("<IQ", frame, 1)
                out.messages.setdefault(sub_of[sub], []).append((t_ns, frame[13:]))
                if read_delay_s:
                    await asyncio.sleep(read_delay_s)        # a slow client
            if until is not None and until(out):
                break
    return out


def collect(url: str, topics: list[str] | None = None, seconds: float = 10.0,
            until: Callable[[Received], bool] | None = None,
            read_delay_s: float = 0.0) -> Received:
    """Connect, subscribe to ``topics`` (None: every advertised one), and collect for
    ``seconds`` or until ``until(received)`` is true."""
    return asyncio.run(_collect(url, topics, seconds, until, read_delay_s))


def layout_topics(layout: dict) -> list[str]:
    """The topics a Foxglove layout's panels read (what the app subscribes to with it):
    each message path's part before its first field (topic names hold no dot)."""
    out: set[str] = set()
    for cfg in layout.get("configById", {}).values():
        paths = [p["value"] for p in cfg.get("paths", [])]
        paths += [cfg["xAxisPath"]["value"]] if "xAxisPath" in cfg else []
        paths += [cfg[k] for k in ("topicPath", "topicToRender") if k in cfg]
        out.update(p.split(".", 1)[0] for p in paths)
    return sorted(out)
