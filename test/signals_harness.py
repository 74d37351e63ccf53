"""Stopping a gear-sim process with the signals a ROS user produces, at a chosen moment.

Used by ``test_signals.py`` (each pattern a few times) and by
``stress_signals.py`` (each pattern 30 times or more, with counts).

Patterns:
* ``sigint``:  one SIGINT to the process (Ctrl-C of a lone process);
* ``launch``:  SIGINT to the whole process group, then a second SIGINT to the
  process (Ctrl-C in a terminal running ``ros2 launch``: the terminal signals
  the group, then launch signals each of its processes);
* ``sigterm``: one SIGTERM (``kill``, systemd, launch's escalation).

Phases: ``startup`` (during the imports and the kernel's compilation),
``settling`` (the recorder has just created its file, the simulator is
being built and settles),
``stream`` (blocks are flowing).

A clean stop: no traceback, no crash, a recording that is a finished, readable
MCAP file (or no file at all when the stop came before the recorder was built),
and an honest exit code: 0 when the recording holds the stream, 3 with "no
stream arrived" when the stop came before the simulator's first block (a
stop while it settles).
"""

from __future__ import annotations

import os
import queue
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PATTERNS = ("sigint", "launch", "sigterm")
PHASES = ("startup", "settling", "stream")


def _reader(stream, q):
    for line in iter(stream.readline, ""):
        q.put(line)
    q.put(None)


def stop_once(pattern: str, phase: str, out: Path, timeout: float = 120.0) -> dict:
    """Start a pipeline recording to ``out``, stop it with ``pattern`` during
    ``phase``; returns what happened and whether it was clean."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    if out.exists():
        out.unlink()
    p = subprocess.Popen([sys.executable, "-m", "gear_sim_ros.cli", "pipeline", "--ros-args",
                          "-p", f"output:={out}"], cwd=ROOT, env=env, text=True,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                         start_new_session=True)      # its own process group, like a terminal's
    q: queue.Queue = queue.Queue()
    threading.Thread(target=_reader, args=(p.stderr, q), daemon=True).start()
    lines: list[str] = []
    deadline = time.monotonic() + timeout
    if phase == "startup":
        time.sleep(0.3)                 # python is up, rclpy/numba are loading
    elif phase == "settling":
        # the recorder creates its file, then the simulator settles (its kernel
        # loads and runs 0.5 s of simulated time) before it says "simulating at"
        while time.monotonic() < deadline and p.poll() is None and not out.exists():
            time.sleep(0.005)
    else:                               # stream: the simulator has started, then data flow
        while time.monotonic() < deadline:
            try:
                line = q.get(timeout=0.5)
            except queue.Empty:
                continue
            if line is None:
                break
            lines.append(line)
            if "simulating at" in line:
                break
        # wait for the recording file to grow instead of a fixed time
        size0 = out.stat().st_size if out.exists() else 0
        while time.monotonic() < deadline and p.poll() is None:
            if out.exists() and out.stat().st_size > size0 + 200_000:
                break
            time.sleep(0.05)
    if p.poll() is None:
        if pattern == "sigint":
            p.send_signal(signal.SIGINT)
        elif pattern == "sigterm":
            p.send_signal(signal.SIGTERM)
        else:
            os.killpg(p.pid, signal.SIGINT)
            time.sleep(0.05)
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
    try:
        p.wait(timeout=max(5.0, deadline - time.monotonic()))
    except subprocess.TimeoutExpired:
        p.kill()
        p.wait()
    while True:
        try:
            line = q.get(timeout=2.0)
        except queue.Empty:
            break
        if line is None:
            break
        lines.append(line)
    err = "".join(lines)
    result = {"pattern": pattern, "phase": phase, "code": p.returncode, "stderr": err,
              "file": "none"}
    problems = []
    before_the_stream = p.returncode == 3 and "no stream arrived" in err and \
        "0 blocks" in err
    if p.returncode != 0 and not before_the_stream:
        problems.append(f"exit {p.returncode}")
    if "Traceback" in err:
        problems.append("traceback")
    if out.exists():
        from gear_sim_ros.recording.errors import RecordingError
        from gear_sim_ros.recording.reader import topics
        try:
            topics(out)
            result["file"] = "finished"
        except RecordingError as e:
            result["file"] = "unfinished"
            problems.append(f"recording not finished: {e}")
        if "recording INCOMPLETE" in err:
            problems.append("recording incomplete")
    result["problems"] = problems
    result["clean"] = not problems
    return result
