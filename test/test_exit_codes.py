"""The exit-code table of the docs (docs/reference/exit-codes.md), held to the commands.

One test per code in the table; a code the table gains without a test here, or
a test of a code the table lost, fails the first test.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TABLE = ROOT / "docs" / "reference" / "exit-codes.md"
pytestmark = pytest.mark.system


def documented_codes() -> set[int]:
    rows = re.findall(r"^\| (\d+) \|", TABLE.read_text(), re.M)
    return {int(r) for r in rows}


def codes_with_a_test() -> set[int]:
    return {int(m.group(1)) for name in globals()
            if (m := re.fullmatch(r"test_exit_(\d+)_.*", name))}


def test_every_documented_code_has_its_test():
    assert documented_codes() == codes_with_a_test() == {0, 2, 3, 130, 143}


def gear_sim(*args, cwd, timeout=120):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "gear_sim_ros.cli", *map(str, args)],
                          cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout,
                          stdin=subprocess.DEVNULL)


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    from test_cli_errors import write_recording
    path = tmp_path_factory.mktemp("rec") / "run.mcap"
    write_recording(path, 1.0)
    return path


def test_exit_0_done(recording, tmp_path):
    r = gear_sim("info", recording, cwd=tmp_path)
    assert r.returncode == 0 and "/gearbox/vibration" in r.stdout, r.stderr


def _ctrl_c_once_up(args, ready, cwd):
    """Start ``gear-sim ARGS``, wait for the line ``ready`` on stderr, send SIGINT:
    (exit code, stderr)."""
    from test_packaging import Process
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    p = subprocess.Popen([sys.executable, "-m", "gear_sim_ros.cli", *args], cwd=cwd, env=env,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    proc = Process(p, cwd)
    try:
        proc.wait_for_line(ready)
        code = proc.stop(signal.SIGINT)
    finally:
        proc.kill()
    return code, proc.err


def test_exit_0_a_node_stopped_by_ctrl_c(tmp_path):
    code, err = _ctrl_c_once_up(["simulator"], r"simulating at", tmp_path)
    assert code == 0, err


def test_exit_2_bad_input(tmp_path):
    r = gear_sim("analyze", "no_such.mcap", "--out", "o", cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.startswith("gear-sim: error: "), r.stderr
    assert not (tmp_path / "o").exists()


def test_exit_3_a_recording_without_a_stream(tmp_path):
    code, err = _ctrl_c_once_up(["recorder", "--ros-args", "-p", "output:=r.mcap"],
                                r"recording \d+ topic", tmp_path)
    assert code == 3 and "no stream arrived" in err, (code, err)
    assert (tmp_path / "r.mcap").is_file()          # finished, and said to be empty


def test_exit_3_a_detector_that_fails_on_cases(tmp_path):
    from gear_sim_ros import dataset as D
    spec = tmp_path / "spec.yaml"
    spec.write_text("seed: 2\nduration_s: 1.0\nsettle_s: 0.1\ngrid: {severity: [0.0, 1.0]}\n"
                    "random: {cases: 2}\nscenario: {kind: onset, onset_s: [0.3, 0.6]}\n")
    assert D.run_dataset(spec, tmp_path / "ds", workers=0).ok
    (tmp_path / "failing.py").write_text("def f(window, fs, start):\n"
                                         "    raise RuntimeError('boom')\n")
    r = gear_sim("score", "ds", "--out", "o", "--workers", "0", "--detector", "failing:f",
                 "--window-s", "0.5", "--hop-s", "0.25", cwd=tmp_path)
    assert r.returncode == 3, r.stderr
    assert "failing:f raised RuntimeError: boom" in r.stderr


def _interrupt(tmp_path, sig):
    from test_dataset import _run_until, write_spec
    spec = write_spec(tmp_path / "spec.yaml", {"seed": 4, "duration_s": 0.5, "settle_s": 0.0,
                                               "random": {"cases": 3}, "scenario": "none"})
    return _run_until(tmp_path, sig.name, ["dataset", str(spec), "--out",
                                           str(tmp_path / "ds"), "--workers", "0"], 1, sig)


def test_exit_130_ctrl_c(tmp_path):
    rc, text = _interrupt(tmp_path, signal.SIGINT)
    assert rc == 130 and "interrupted (SIGINT)" in text and "Traceback" not in text, text


def test_exit_143_sigterm(tmp_path):
    rc, text = _interrupt(tmp_path, signal.SIGTERM)
    assert rc == 143 and "interrupted (SIGTERM)" in text and "Traceback" not in text, text
