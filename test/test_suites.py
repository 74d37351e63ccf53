"""The shipped benchmark suites (config/benchmarks): each loads, plans to its declared
size, and its smoke subset builds and scores through `gear-sim score --suite NAME
--smoke` as a user runs it; a second run reuses and verifies the data."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from gear_sim_ros import dataset as D
from gear_sim_ros.apps import suites as S

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted(p.stem for p in (ROOT / "config" / "benchmarks").glob("*.yaml"))


def test_the_shipped_suites_are_the_documented_ones():
    assert SHIPPED == ["bearing", "nonstationary", "paper", "realistic"] == S.names()


@pytest.mark.parametrize("name", SHIPPED)
def test_a_suite_is_sized_for_its_declared_auc_interval(name):
    """Its rows, under its protocol, give the evaluation split an AUC 95 % half-width of at
    most 0.02 (the issue's target, at the planning AUC) and a fifth of its cases healthy."""
    s = S.load_suite(name)
    spec = D.parse_spec(s.spec, str(s.source), base_dir=s.source.parent)
    size = S.sizing(spec.rows, s.protocol)
    assert size["cases"] == len(spec.rows) == 150
    assert size["auc_half_width"] <= 0.02, size
    assert size["healthy_cases"] >= 0.2 * size["cases"]
    assert size["faulty_windows"] > 2000 and size["healthy_windows"] > 3000
    smoke = S.load_suite(name, smoke=True)
    rows = D.parse_spec(smoke.spec, str(smoke.source), base_dir=smoke.source.parent).rows
    assert len(rows) <= 15 and all(r["duration_s"] <= 6.0 for r in rows)
    assert smoke.label == f"{name}-v{s.version}-smoke" and smoke.protocol == s.protocol


def test_the_sizing_counts_windows_as_the_protocol_labels_them():
    """One healthy case of 20 s: 39 windows of 1 s every 0.5 s (starts 0 .. 19 s); one
    with its onset at 10 s: 19 healthy windows ending by then (the last [9, 10)), 19
    faulty ones starting from it, and [9.5, 10.5) straddling, counted for neither."""
    fs = 51200.0
    healthy = {"sample_rate_hz": fs, "samples": int(20 * fs), "changes": [],
               "initial": {}, "condition": {"severity": 0.0}, "settle_s": 0.5}
    faulty = dict(healthy, changes=[[int(10 * fs), {"severity": 0.3}]],
                  initial={"severity": 0.0}, condition={"severity": 0.3})
    size = S.sizing([healthy, faulty], S.Protocol())
    assert (size["healthy_windows"], size["faulty_windows"]) == (39 + 19, 19)
    assert size["healthy_hours"] == pytest.approx(30.0 / 3600)
    assert size["simulated_hours"] == pytest.approx(41.0 / 3600)


def _gear_sim(*args, cwd):
    env = dict(os.environ, PYTHONPATH=str(ROOT), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    return subprocess.run([sys.executable, "-m", "gear_sim_ros.cli", *args], cwd=cwd,
                          env=env, capture_output=True, text=True, timeout=900)


@pytest.mark.system
@pytest.mark.parametrize("name", SHIPPED)
def test_a_suites_smoke_subset_builds_scores_and_is_reused(name, tmp_path):
    r = _gear_sim("score", "--suite", name, "--smoke", "--out", "report", "--workers", "0",
                  cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    version = S.load_suite(name).version
    data = tmp_path / "suites" / f"{name}-v{version}-smoke"
    digest = D.load(data).hash
    assert f"hash {digest[:16]}" in r.stderr
    summary = json.loads((tmp_path / "report" / "summary.json").read_text())
    assert summary["dataset"]["hash"] == digest
    assert summary["dataset"]["suite"]["label"] == f"{name}-v{version}-smoke"
    suite = S.load_suite(name, smoke=True)
    assert summary["protocol"]["channel"] == suite.protocol.channel
    assert summary["protocol"]["angle"] == suite.protocol.angle
    assert {d for d in summary["detectors"]} >= {"rms", "fm4", "na4"}
    # again: nothing rebuilt, every file verified, the same hash
    again = _gear_sim("score", "--suite", name, "--smoke", "--out", "report2", "--workers",
                      "0", cwd=tmp_path)
    assert again.returncode == 0, again.stderr[-3000:]
    assert " 0 written, " in again.stderr and f"hash {digest[:16]}" in again.stderr
    # another suite named on this one's folder is refused before anything is removed
    other = next(n for n in SHIPPED if n != name)
    before = sorted((p.name, p.stat().st_size) for p in data.iterdir())
    wrong = _gear_sim("score", "--suite", other, "--smoke", str(data), "--out", "report4",
                      cwd=tmp_path)
    assert wrong.returncode == 2 and f"not suite {other}-v" in wrong.stderr, wrong.stderr
    assert sorted((p.name, p.stat().st_size) for p in data.iterdir()) == before
    if suite.healthy:
        # the healthy supplement: simulated again, the same samples (its hash), its
        # windows in every detector's false-alarm exposure; skipped on request
        sup = summary["dataset"]["healthy_supplement"]
        second = json.loads((tmp_path / "report2" / "summary.json").read_text())
        assert sup["cases"] == suite.healthy["cases"]
        assert second["dataset"]["healthy_supplement"] == sup
        assert f"healthy supplement: {sup['cases']} healthy cases" in r.stdout
        for d in summary["detectors"].values():
            assert d["supplement"]["cases"] == sup["cases"]
            assert d["healthy_hours"] > d["supplement"]["healthy_hours"] > 0
        skip = _gear_sim("score", "--suite", name, "--smoke", "--out", "report3",
                         "--workers", "0", "--no-healthy-supplement", cwd=tmp_path)
        assert skip.returncode == 0, skip.stderr[-3000:]
        assert "healthy supplement" not in skip.stderr + skip.stdout
        third = json.loads((tmp_path / "report3" / "summary.json").read_text())
        assert "healthy_supplement" not in third["dataset"]
        for n, d in third["detectors"].items():
            assert d["auc"] == summary["detectors"][n]["auc"] and "supplement" not in d
            assert d["healthy_hours"] == pytest.approx(
                summary["detectors"][n]["healthy_hours"]
                - summary["detectors"][n]["supplement"]["healthy_hours"])


@pytest.mark.system
def test_a_suite_refuses_a_protocol_option_and_an_unknown_name(tmp_path):
    r = _gear_sim("score", "--suite", "paper", "--channel", "gear_y", cwd=tmp_path)
    assert r.returncode == 2 and "--channel" in r.stderr and "fixes its scoring" in r.stderr
    # an option given with the protocol's default value is refused too: bearing scores
    # housing_input_y on the tacho's angle, and this user would think it scored pinion_y
    for opt, value in (("--channel", "pinion_y"), ("--angle", "exact"), ("--hop-s", "0.5")):
        r = _gear_sim("score", "--suite", "bearing", opt, value, cwd=tmp_path)
        assert r.returncode == 2 and opt in r.stderr and "fixes its scoring" in r.stderr
    r = _gear_sim("score", "--suite", "nope", cwd=tmp_path)
    assert r.returncode == 2 and "no such suite" in r.stderr and "realistic" in r.stderr
    r = _gear_sim("score", "--smoke", cwd=tmp_path)
    assert r.returncode == 2 and "--smoke" in r.stderr
    r = _gear_sim("score", str(tmp_path), "--no-healthy-supplement", cwd=tmp_path)
    assert r.returncode == 2 and "--no-healthy-supplement" in r.stderr
    assert not (tmp_path / "suites").exists() and not (tmp_path / "score_out").exists()
