"""Flow control of a block stream: the producer's side of the bookkeeping (no rclpy).

DDS gives no lossless delivery under backpressure: RELIABLE + KEEP_LAST(n)
overwrites what a subscriber more than ``n`` messages behind has not yet
acknowledged, and KEEP_ALL makes ``publish`` block and then fail (see
docs: guarantees). So the package's own consumers acknowledge at the
application level what they have processed, and a producer never publishes
a block more than ``window`` blocks past the slowest of them. With ``window``
well below the queue depth, no queue can overflow: lossless by construction.

Consumers are identified by name. A consumer that has said hello but not yet
acknowledged a block holds the stream from the block published when its
hello arrived. Only consumers that acknowledge can hold the stream back: an
unknown subscriber never can (it may lose data, as DDS decides).
"""

from __future__ import annotations

from collections import deque


class FlowWindow:
    def __init__(self, window: int = 32) -> None:
        if window < 1:
            raise ValueError(f"window = {window!r} is not allowed: must be >= 1")
        self.window = int(window)
        self.published = 0                 # blocks published so far
        self._sent: deque[tuple[int, int]] = deque()        # (stamp_ns, sequence) of recent blocks
        self.consumers: dict[str, int] = {}    # name -> sequence of the next block it needs
        self.held = 0                      # times publish was refused (the stream waited)

    def sent(self, stamp_ns: int) -> None:
        """Register one published block by its stamp."""
        self._sent.append((int(stamp_ns), self.published))
        self.published += 1
        # keep what an acknowledgement can name: nobody is more than `window` behind
        while len(self._sent) > 4 * self.window + 16:
            self._sent.popleft()

    def hello(self, name: str) -> None:
        """A consumer announced itself: it needs every block from the next one on."""
        self.consumers.setdefault(name, self.published)

    def ack(self, name: str, stamp_ns: int) -> None:
        """``name`` has processed every block up to and including the one stamped
        ``stamp_ns``. An unknown stamp (from another run, or long gone) only
        registers the consumer."""
        seq = None
        for s, q in reversed(self._sent):
            if s == stamp_ns:
                seq = q
                break
            if s < stamp_ns:
                break
        if seq is None:
            self.hello(name)
            return
        self.consumers[name] = max(self.consumers.get(name, 0), seq + 1)

    def drop(self, name: str) -> None:
        """A consumer left: it holds nothing back any more."""
        self.consumers.pop(name, None)

    def behind(self) -> tuple[str | None, int]:
        """The slowest consumer and how many published blocks it has not acknowledged."""
        if not self.consumers:
            return None, 0
        name = min(self.consumers, key=self.consumers.__getitem__)
        return name, self.published - self.consumers[name]

    def may_send(self) -> bool:
        """True if one more block may be published now."""
        ok = self.behind()[1] < self.window
        if not ok:
            self.held += 1
        return ok
