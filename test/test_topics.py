"""The topic registry is the one place a topic is named, and it says what the streams hold."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import numpy as np
import pytest

from gear_sim_ros import topics as T

PKG = Path(__file__).resolve().parents[1] / "gear_sim_ros"


def string_literals(path: Path) -> list[tuple[int, str]]:
    """Every string constant of a module (f-string parts too), with its line."""
    return [(n.lineno, n.value) for n in ast.walk(ast.parse(path.read_text()))
            if isinstance(n, ast.Constant) and isinstance(n.value, str)]


def test_each_topic_name_is_written_once_in_the_package():
    names = {v for t in T.TOPICS for v in (t.name, t.absolute, t.ack, "/" + t.ack.lstrip("/"))}
    found: dict[str, list[str]] = {}
    for f in sorted(PKG.rglob("*.py")):
        for line, value in string_literals(f):
            if value in names:
                found.setdefault(value, []).append(f"{f.relative_to(PKG)}:{line}")
    elsewhere = {k: [w for w in v if not w.startswith("topics.py:")] for k, v in found.items()}
    assert not any(elsewhere.values()), elsewhere
    # and in the registry each once
    assert all(len(v) == 1 for v in found.values()), found


def test_the_rule_sees_a_name_written_again(tmp_path):
    f = tmp_path / "m.py"
    f.write_text('X = "gearbox/vibration"\ndef f():\n    return f"{1}" + "/clock"\n')
    assert [v for _l, v in string_literals(f)] == ["gearbox/vibration", "/clock"]


def test_names_types_and_qos_are_sound():
    assert len({t.name for t in T.TOPICS}) == len(T.TOPICS)
    for t in T.TOPICS:
        assert re.fullmatch(r"/?[a-z][a-z0-9_]*(/[a-z][a-z0-9_]*)*", t.name), t.name
        assert re.fullmatch(r"\w+/msg/\w+", t.type_name), t.type_name
        assert t.qos.reliability in ("reliable", "best_effort")
        assert t.qos.durability in ("volatile", "transient_local")
        assert t.qos.depth >= 1
    # flow control is lossless only if the window fits the queues
    assert T.VIBRATION.qos.depth > T.FLOW_WINDOW


def test_the_condition_topics_columns_are_what_the_simulator_writes(cfg):
    from gear_sim_ros.physics.stream import condition_columns
    cols = condition_columns(cfg.condition, 0, 51200.0, 0.0, (58, 47))
    assert tuple(cols) == T.CONDITION_TOPIC.columns


def test_the_sample_streams_columns_are_the_simulators(cfg):
    from gear_sim_ros.physics.simulator import GearboxSimulator
    b = GearboxSimulator(cfg.params, cfg.condition).advance(64)
    for c in T.VIBRATION.columns + T.GROUND_TRUTH.columns:
        assert b.column(c).shape == (64,), c


def test_every_indicator_column_has_its_unit_by_pattern():
    from gear_sim_ros.analysis.indicators import GearSpec, IndicatorEngine
    patterns = [re.compile(re.escape(k).replace(re.escape("<channel>"), r"\w+")
                           .replace(re.escape("<k>"), r"\d+").replace(re.escape("<n>"), r"\d+")
                           + "$") for k in T.INDICATORS.units]
    names = IndicatorEngine(GearSpec(58, 47), n_harmonics=10, n_sidebands=6).names()
    for name in ["t_start_s", "t_end_s", "shaft_hz", "speed_variation", "nonstationary"] + \
            [f"pinion_y.{n}" for n in names]:
        assert any(p.match(name) for p in patterns), name


@pytest.mark.parametrize("topic", [t for t in T.TOPICS if t.units], ids=lambda t: t.name)
def test_the_units_document_holds_every_table_topic(topic):
    doc = T.units_document("x")
    assert doc["format_version"] == T.FORMAT_VERSION
    assert doc["units"][topic.name] == dict(topic.units)


def test_find_takes_a_namespaced_recording():
    assert T.find(["/rig1/gearbox/vibration", "/clock"], T.VIBRATION) == \
        "/rig1/gearbox/vibration"
    assert T.find(["/clock"], T.VIBRATION) is None
    assert T.find(np.array(["/clock"]), T.CLOCK_TOPIC) == "/clock"
