"""The plain commands (analyze, study, recover, info) on bad input and on
recordings with gaps, run as a user runs them (a subprocess)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gear_sim_ros import __version__

ROOT = Path(__file__).resolve().parents[1]
BLOCK = 512


def gear_sim(*args, cwd, timeout=120):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "gear_sim_ros.cli", *map(str, args)],
                          cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


def write_recording(path, seconds, drop_blocks=(), condition_edit=None):
    """An MCAP file as the recorder writes it: the condition table, then
    ``seconds`` of simulated vibration in blocks of 512, without the blocks
    whose indices are in ``drop_blocks``; ``condition_edit(cols)`` may change the
    condition row (to make one as an older version wrote it). Returns the sample rate."""
    from rclpy.serialization import serialize_message

    from gear_sim_ros.config import load_config
    from gear_sim_ros.physics.simulator import ACC_COLUMNS, GearboxSimulator
    from gear_sim_ros.recording.writer import McapWriter
    from gear_sim_ros.ros.messages import condition_columns, table_msg
    cfg = load_config()
    sim = GearboxSimulator(cfg.params, cfg.condition, seed=cfg.seed)
    fs = cfg.params.sample_rate
    w = McapWriter(path)
    w.add_channel("/gearbox/condition", "sensor_msgs/msg/PointCloud2")
    w.add_channel("/gearbox/vibration", "sensor_msgs/msg/PointCloud2")
    g = cfg.params.geometry
    cond = condition_columns(cfg.condition, 0, fs, sim.table.coulomb_mu,
                             (g.teeth_pinion, g.teeth_gear))
    if condition_edit:
        condition_edit(cond)
    w.write("/gearbox/condition", serialize_message(table_msg(cond, 0, "gearbox")), 0, 0)
    for i in range(int(round(seconds * fs / BLOCK))):
        b = sim.advance(BLOCK)
        if i in drop_blocks:
            continue
        cols = {c: b.acc[:, k].astype(np.float32) for k, c in enumerate(ACC_COLUMNS)}
        cols["pinion_angle"] = b.column("pinion_angle").astype(np.float32)
        t = int(round(b.start_index * 1e9 / fs))
        w.write("/gearbox/vibration", serialize_message(table_msg(cols, t, "gearbox")), t, t)
    w.close()
    return fs


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    path = tmp_path_factory.mktemp("rec") / "run.mcap"
    write_recording(path, 3.0)
    return path


def tree(folder: Path) -> dict:
    """Every path under ``folder`` with its content (None for a folder)."""
    return {p.relative_to(folder): None if p.is_dir() else p.read_bytes()
            for p in sorted(folder.rglob("*"))}


# {rec}: a valid 3 s recording; {magic}: a file with only the MCAP magic;
# "afile": an existing regular file in the working folder
BAD = {
    "analyze-window-too-short": (["analyze", "{rec}", "--out", "o", "--window-s", "0.1"],
                                 ["--window-s = 0.1", "0.400 s"]),
    "analyze-window-negative": (["analyze", "{rec}", "--out", "o", "--window-s", "-1"],
                                ["--window-s = -1.0", "0 for automatic"]),
    "analyze-window-nan": (["analyze", "{rec}", "--out", "o", "--window-s", "nan"],
                           ["--window-s = nan"]),
    "analyze-hop-zero": (["analyze", "{rec}", "--out", "o", "--hop-s", "0"],
                         ["--hop-s = 0.0", "[0.01, 600]"]),
    "analyze-channel": (["analyze", "{rec}", "--out", "o", "--channel", "foo"],
                        ["--channel = 'foo'", "pinion_y"]),
    "analyze-out-is-a-file": (["analyze", "{rec}", "--out", "afile"],
                              ["--out = 'afile'", "existing file"]),
    "analyze-out-under-a-file": (["analyze", "{rec}", "--out", "afile/sub/o"],
                                 ["--out = 'afile/sub/o'", "afile is a file"]),
    "analyze-out-unwritable": (["analyze", "{rec}", "--out", "/proc/gear_sim_x/o"],
                               ["--out = '/proc/gear_sim_x/o'"]),
    "study-channel": (["study", "--channel", "foo", "--out", "o"],
                      ["--channel = 'foo'", "pinion_x, pinion_y"]),
    "study-settle-negative": (["study", "--settle", "-1", "--out", "o"],
                              ["--settle = -1.0", ">= 0"]),
    "study-out-is-a-file": (["study", "--out", "afile"], ["--out = 'afile'", "existing file"]),
    "study-out-under-a-file": (["study", "--out", "afile/o"],
                               ["--out = 'afile/o'", "afile is a file"]),
    "study-out-unwritable": (["study", "--out", "/proc/gear_sim_x"],
                             ["--out = '/proc/gear_sim_x'"]),
    "recover-folder-missing": (["recover", "{rec}", "nodir/sub/new.mcap"],
                               ["nodir/sub/new.mcap", "nodir/sub does not exist"]),
    "recover-under-a-file": (["recover", "{rec}", "afile/new.mcap"],
                             ["afile/new.mcap", "not a folder"]),
    "recover-nothing-recoverable": (["recover", "{magic}", "new.mcap"],
                                    ["magic.mcap", "nothing to recover"]),
    # --overwrite must not destroy the file when there is nothing to put in it
    "recover-nothing-overwrite": (["recover", "{magic}", "afile", "--overwrite"],
                                  ["magic.mcap", "nothing to recover"]),
}


@pytest.mark.system
@pytest.mark.parametrize("case", list(BAD))
def test_bad_input_fails_with_one_line_and_leaves_nothing(case, recording, tmp_path):
    template, fragments = BAD[case]
    (tmp_path / "afile").write_text("keep me")
    magic = tmp_path / "magic.mcap"
    magic.write_bytes(b"\x89MCAP0\r\n")
    before = tree(tmp_path)
    args = [a.format(rec=recording, magic=magic) for a in template]
    r = gear_sim(*args, cwd=tmp_path)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert "Traceback" not in r.stderr
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("gear-sim: error: "), lines[0]
    for f in fragments:
        assert f in lines[0], (f, lines[0])
    assert tree(tmp_path) == before
    assert not Path("/proc/gear_sim_x").exists()


@pytest.mark.system
def test_info_says_when_a_recording_has_no_topics(tmp_path):
    from mcap.writer import Writer
    path = tmp_path / "empty.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="ros2", library="test")
        w.finish()
    r = gear_sim("info", path, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines() == [f"{path}: no topics (a valid recording with "
                                             "nothing in it)"]


@pytest.mark.system
def test_info_and_recover_of_a_good_recording(recording, tmp_path):
    r = gear_sim("info", recording, cwd=tmp_path)
    assert r.returncode == 0 and "/gearbox/vibration" in r.stdout
    r = gear_sim("recover", recording, "fixed.mcap", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "/gearbox/vibration 300" in r.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fixed.mcap"]   # no .partial left


# --- a recording with gaps ------------------------------------------------------------

DROPPED = range(100, 105)          # 3 s in blocks of 512 at 51.2 kHz: 1.00 s to 1.05 s


@pytest.fixture(scope="module")
def gap_analysis(tmp_path_factory):
    import csv
    import json
    d = tmp_path_factory.mktemp("gaps")
    fs = write_recording(d / "gaps.mcap", 3.0, drop_blocks=set(DROPPED))
    r = gear_sim("analyze", d / "gaps.mcap", "--out", d / "a", cwd=d)
    assert r.returncode == 0, r.stderr
    summary = json.loads((d / "a" / "summary.json").read_text())
    rows = list(csv.DictReader((d / "a" / "indicators.csv").read_text().splitlines()))
    return fs, r.stdout, summary, rows


@pytest.mark.system
def test_analyze_names_the_gap_in_stream_time(gap_analysis):
    fs, stdout, s, _rows = gap_analysis
    gap_start, gap_end = DROPPED[0] * BLOCK / fs, (DROPPED[-1] + 1) * BLOCK / fs
    assert s["gaps"] == [{"t_start_s": pytest.approx(gap_start, abs=1e-9),
                          "t_end_s": pytest.approx(gap_end, abs=1e-9),
                          "missing_samples": len(DROPPED) * BLOCK}]
    assert s["missing_samples"] == len(DROPPED) * BLOCK
    assert "1 gap(s), 2560 samples missing" in stdout.strip().splitlines()[-1]


@pytest.mark.system
def test_analyze_segments_cover_exactly_the_samples_present(gap_analysis):
    fs, _out, s, _rows = gap_analysis
    present = (300 - len(DROPPED)) * BLOCK
    assert s["samples"] == present and s["blocks"] == 300 - len(DROPPED)
    expected = [(0, DROPPED[0] * BLOCK), ((DROPPED[-1] + 1) * BLOCK, 300 * BLOCK)]
    assert [(round(g["t_start_s"] * fs), round(g["t_end_s"] * fs)) for g in s["segments"]] \
        == expected
    assert [g["samples"] for g in s["segments"]] == [b - a for a, b in expected]
    assert sum(g["samples"] for g in s["segments"]) == present
    # segments and gaps tile the stream, in order
    for before, gap, after in zip(s["segments"], s["gaps"], s["segments"][1:], strict=False):
        assert before["t_end_s"] == gap["t_start_s"] and gap["t_end_s"] == after["t_start_s"]


@pytest.mark.system
def test_analyze_no_window_or_spectrum_segment_spans_the_gap(gap_analysis):
    fs, _out, s, rows = gap_analysis
    gap = s["gaps"][0]
    assert len(rows) == s["windows"] == 3     # 1 s windows, 0.5 s hop: 1 before, 2 after
    for r in rows:
        t0, t1 = float(r["t_start_s"]), float(r["t_end_s"])
        assert t1 <= gap["t_start_s"] + 1e-9 or t0 >= gap["t_end_s"] - 1e-9, (t0, t1)
    # Welch segments taken within each segment only: 2 in the first, 5 in the
    # second (8 if they ran across the splice)
    sp = s["spectrum"]
    step = sp["nperseg"] // 2
    within = [(g["samples"] - sp["nperseg"]) // step + 1 for g in s["segments"]
              if g["samples"] >= sp["nperseg"]]
    assert sp["welch_segments_averaged"] == sum(within) == 7
    assert sp["segments_used"] == [0, 1] and "note" not in sp


def test_welch_of_stretches_is_free_of_the_splice():
    from gear_sim_ros.analysis.spectrum import welch_amplitude_spectrum
    from gear_sim_ros.apps.analyze import contiguous_welch
    fs, n = 51200.0, 40000
    t = np.arange(n) / fs
    a = np.sin(2 * np.pi * 1450 * t)
    b = np.sin(2 * np.pi * 1450 * t + 2.0)    # resumes at another phase, as after a gap
    f, amp, count, used = contiguous_welch([a, b], fs, 16384)
    far = (f > 5000) & (f < 20000)
    assert count == 2 * ((n - 16384) // 8192 + 1) and used == [0, 1]
    assert amp[np.argmin(abs(f - 1450))] == pytest.approx(1.0, rel=1e-6)   # on a bin
    _f, spliced = welch_amplitude_spectrum(np.concatenate([a, b]), fs, 16384)
    assert amp[far].max() < 1e-6 < spliced[far].max()
    # nothing long enough: said, not raised
    assert contiguous_welch([a[:100]], fs, 16384) == (None, None, 0, [])


def test_trend_lines_break_between_windows_not_one_hop_apart():
    from types import SimpleNamespace

    from gear_sim_ros.apps.analyze import trend_breaks
    fs = 51200.0
    win = lambda t0: SimpleNamespace(t_start_s=t0)  # noqa: E731
    gaps = [{"t_start_s": 1.0, "t_end_s": 1.05}]
    assert trend_breaks([win(0.0), win(0.5), win(1.05), win(1.55)], 0.5, fs, gaps) == [2]
    # hop longer than the window: the restart after the gap happens to come
    # sooner than one hop, still not adjacent
    gaps = [{"t_start_s": 4.0, "t_end_s": 4.01}]
    assert trend_breaks([win(0.0), win(3.0), win(4.01), win(7.01)], 3.0, fs, gaps) == [2]
    assert trend_breaks([win(0.0), win(0.5), win(1.0)], 0.5, fs, []) == []


def _as_v01(cols):
    # the condition row of gear_sim_ros 0.1: no teeth, no ratio, no format, the old name
    for k in ("teeth_pinion", "teeth_gear", "ratio", "format_version"):
        del cols[k]
    cols["sensor_noise"] = cols.pop("sensor_noise_ms2")


@pytest.mark.system
def test_a_v01_recording_still_analyses_and_says_so(tmp_path):
    rec = tmp_path / "old.mcap"
    write_recording(rec, 2.0, condition_edit=_as_v01)
    r = gear_sim("analyze", str(rec), "--out", "o", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "made by gear_sim_ros 0.1" in r.stderr
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["format_version"] == 1 and s["teeth_pinion"] == 58 and s["windows"] == 3
    assert "0.1" in s["teeth_from"]


@pytest.mark.system
def test_a_recording_of_a_newer_format_is_one_line_naming_its_maker(tmp_path):
    rec = tmp_path / "new.mcap"
    write_recording(rec, 1.0, condition_edit=lambda c: c.update(
        format_version=np.array([99], np.int32)))
    r = gear_sim("analyze", str(rec), "--out", "o", cwd=tmp_path)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    assert "stream format 99" in lines[0] and f"gear_sim_ros {__version__}" in lines[0]
    assert not (tmp_path / "o").exists()
