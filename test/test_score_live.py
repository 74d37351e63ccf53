"""``gear-sim score --live``: a detector node per case, the case replayed into it."""

import sys

import numpy as np
import pytest

from gear_sim_ros import dataset as D
from gear_sim_ros.apps import score as S

pytestmark = pytest.mark.system

SPEC = {"seed": 5, "duration_s": 2.0, "settle_s": 0.2,
        "grid": {"severity": [0.0, 1.0, 0.5]},
        "scenario": {"kind": "onset", "onset_s": [0.8, 1.2]}}
PROTO = S.Protocol(window_s=0.5, hop_s=0.25, calibration_fraction=0.34)
DETECTOR = [sys.executable, "-m", "gear_sim_ros.ros.entry", "detector", "--ros-args",
            "-p", "window_s:=0.5", "-p", "hop_s:=0.25", "-p", "threshold:=1.0"]


def test_the_live_detector_sees_every_window_and_matches_offline(tmp_path):
    import shlex

    from gear_sim_ros.ros.score_live import run_live
    ds = tmp_path / "ds"
    assert D.run_dataset(D.parse_spec(SPEC, "t"), ds, workers=0).ok
    cmd = shlex.join(DETECTOR)
    r = run_live(ds, cmd, str(tmp_path / "live"), PROTO, rate=20.0)
    assert not r["errors"], r["errors"]
    data = D.load(ds)
    windows = r["live"]["windows"]
    assert len(windows) == len(data)
    n, hop = 25600, 12800
    for i, row in enumerate(data.rows()):
        w = windows[row["case_id"]]
        # lossless: every window of the case, in order, none twice
        assert w["start_sample"] == list(range(0, 2 * 51200 - n + 1, hop))
        # each score is the RMS of exactly those samples of the recorded file
        x = data.columns(i, ["pinion_y"])["pinion_y"].astype(float)
        want = [np.sqrt(np.mean((x[a:a + n] - x[a:a + n].mean()) ** 2))
                for a in w["start_sample"]]
        assert np.allclose(w["scores"], want, rtol=1e-9)
        assert w["alarms"] == [s >= 1.0 for s in want]
    # the report names the data it scored, as an offline report does
    assert r["dataset"]["hash"] == data.hash and r["dataset"]["complete"] == len(data)
    assert f"hash {data.hash[:16]}" in (tmp_path / "live" / "summary.md").read_text()


def test_a_detector_that_dies_is_reported_per_case(tmp_path):
    from gear_sim_ros.ros.score_live import run_live
    ds = tmp_path / "ds"
    assert D.run_dataset(D.parse_spec({**SPEC, "grid": {"severity": [0.0, 1.0]}}, "t"), ds,
                         workers=0).ok
    r = run_live(ds, f"{sys.executable} -c 'import sys; sys.exit(3)'", str(tmp_path / "o"),
                 PROTO)
    died = [e for e in r["errors"] if "exited with 3" in e]
    assert len(died) == 2 and all("\n" not in e and e.startswith("case-") for e in died)
