"""Live scoring: a detector node per case, the case replayed into it (``gear-sim score --live``).

For each complete case of a dataset, in this process: start the detector
command (a fresh process, so no state crosses cases), wait until it
subscribes to ``gearbox/vibration`` and says hello on the flow-control link
(a :class:`~gear_sim_ros.ros.detector.DetectorNode` does), replay the case into
it with flow control (it is never outrun: nothing is lost), collect its rows on
``gearbox/alarm`` (``t_start_s``, ``t_end_s``, ``score``, ``alarm``), stop it
with SIGINT. The windows are the detector's own. The rows are then scored by
the protocol of :mod:`gear_sim_ros.apps.score` (labels, calibration split,
delay, false alarms, AUC, NAB).
"""

from __future__ import annotations

import os
import shlex
import signal
import subprocess
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import PointCloud2

from .. import topics as T
from ..analysis.scoring import window_labels
from ..apps.reports.score import check_files, complete_rows, dataset_record, write_report
from ..apps.score import CaseScore, Protocol, ScoreError, case_onset, splits
from ..apps.score_report import build_report
from ..table import read_columns
from .flow import ack_topic
from .qos import FLOW_QOS, qos_of

#: wall seconds a detector process may take to come up and say hello
START_TIMEOUT_S = 60.0


class _Collector(Node):
    def __init__(self) -> None:
        super().__init__("gear_score_collector")
        self.rows: list[dict] = []
        self.hello = False
        self.create_subscription(PointCloud2, T.ALARM.absolute, self._on_alarm,
                                 qos_of(T.ALARM))
        self.create_subscription(PointCloud2, ack_topic(T.VIBRATION.absolute), self._on_ack,
                                 FLOW_QOS)

    def _on_alarm(self, msg: Any) -> None:
        c = read_columns(msg)
        self.rows.append({k: float(c[k][0]) for k in ("t_start_s", "t_end_s", "score", "alarm")
                          if k in c})

    def _on_ack(self, msg: Any) -> None:
        self.hello = True


def _spin_until(executor: Any, done: Callable[[], bool], timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while not done():
        if time.monotonic() > deadline:
            return False
        executor.spin_once(timeout_sec=0.05)
    return True


def score_case_live(executor: Any, command: list[str], path: str, name: str,
                    rate: float) -> list[dict]:
    """The detector's rows for one case file."""
    from .replay_node import ReplayNode
    collector = _Collector()
    executor.add_node(collector)
    proc = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, start_new_session=True)
    replay = None
    try:
        if not _spin_until(executor, lambda: collector.hello or proc.poll() is not None,
                           START_TIMEOUT_S) or proc.poll() is not None:
            err = (proc.stderr.read().decode(errors="replace").strip().splitlines()
                   if proc.poll() is not None and proc.stderr else [])
            raise ScoreError(f"{name}: the detector ({shlex.join(command)}) "
                             + (f"exited with {proc.returncode}: {err[-1] if err else ''}"
                                if proc.poll() is not None else
                                f"did not say hello within {START_TIMEOUT_S:g} s"))
        replay = ReplayNode(path, rate=rate, shutdown_when_done=False, wait_for_consumers=1,
                            name="gear_score_replay")
        executor.add_node(replay)
        ok = _spin_until(executor, lambda: (replay.done and replay.flow is not None
                                            and replay.flow.behind()[1] == 0)
                         or proc.poll() is not None, 3600.0)
        if proc.poll() is not None:
            raise ScoreError(f"{name}: the detector exited with {proc.returncode} during the "
                             "replay")
        if not ok:
            raise ScoreError(f"{name}: the replay did not finish")
        # the last rows are published before the last acknowledgement: let them arrive
        n = -1
        while n != len(collector.rows):
            n = len(collector.rows)
            _spin_until(executor, lambda: False, 0.3)
        return list(collector.rows)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        if proc.stderr:
            proc.stderr.close()
        for node in (replay, collector):
            if node is not None:
                executor.remove_node(node)
                node.destroy_node()


def run_live(dataset_dir: str | os.PathLike, command: str, out_dir: str,
             proto: Protocol | None = None, *, rate: float = 50.0,
             say: Callable[[str], object] = lambda m: None, suite: dict | None = None,
             verified: bool = False) -> dict:
    """Score a live detector command over a dataset; the report goes to ``out_dir``.
    ``suite`` and ``verified`` as ``apps.reports.score.run_scoring`` takes them."""
    proto = proto or Protocol()
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    proto.check()
    argv = shlex.split(command)
    if not argv:
        raise ScoreError("--live: an empty command")
    ds, rows = complete_rows(dataset_dir)
    if not verified:
        check_files(ds, dataset_dir)
    split = splits(rows, proto.calibration_fraction)
    for line in proto.lines():
        say(line)
    say(f"live: {command} (a fresh process per case; its own windows)")
    own_context = not rclpy.ok()
    if own_context:
        rclpy.init()
    executor = SingleThreadedExecutor()
    cases = []
    try:
        for i, r in enumerate(rows):
            fs = float(r["sample_rate_hz"])
            try:
                got = score_case_live(executor, argv, str(Path(dataset_dir) / r["file"]),
                                      r["case_id"], rate)
            except ScoreError as e:         # reported; the other cases are still scored
                say(str(e))
                cases.append(CaseScore(r, split[r["case_id"]], case_onset(r),
                                       np.zeros(0, np.int64), np.zeros(0, np.int64),
                                       np.zeros(0, np.int8), {command: {"error": str(e)}}))
                continue
            starts = np.array([int(round(g["t_start_s"] * fs)) for g in got], dtype=np.int64)
            ends = np.array([int(round(g["t_end_s"] * fs)) for g in got], dtype=np.int64)
            onset = case_onset(r)
            result: dict[str, dict[str, Any]] = {
                command: {"scores": [g.get("score", float("nan")) for g in got],
                          "alarms": [bool(g.get("alarm", 0.0)) for g in got]}}
            if not got:
                result = {command: {"error": f"{r['case_id']}: the detector published no "
                                             f"row on {T.ALARM.name}"}}
            cases.append(CaseScore(r, split[r["case_id"]], onset, starts, ends,
                                   window_labels(starts, ends, onset), result))
            say(f"[{i + 1}/{len(rows)}] {r['case_id']}: {len(got)} windows")
    finally:
        executor.shutdown()
        if own_context:
            rclpy.try_shutdown()
    report = build_report(cases, [command], proto)
    report["dataset"] = dataset_record(ds, dataset_dir, rows, suite)
    report["live"] = {"command": command, "rate": rate, "windows": {
        c.row["case_id"]: {"start_sample": c.starts.tolist(), "end_sample": c.ends.tolist(),
                           **{k: c.result[command][k] for k in ("scores", "alarms")
                              if k in c.result[command]}} for c in cases}}
    write_report(report, Path(out_dir))
    return report
