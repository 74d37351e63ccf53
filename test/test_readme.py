"""The README's simulator parameter table says what the spec table says.

The spec tables of ``gear_sim_ros.parameters`` drive the ROS declarations,
their ranges, the validation and ``--help``; this test holds the README's
table to them (names, ranges or choices, defaults, read-only), so the two
cannot drift apart.
"""

import re
from pathlib import Path

import pytest

from gear_sim_ros.config import read_parameters
from gear_sim_ros.parameters import STREAM, condition_specs, default_of

ROOT = Path(__file__).resolve().parents[1]


def readme_rows() -> dict:
    text = (ROOT / "README.md").read_text()
    table = text.split("| parameter | range | default | |", 1)[1].split("\n\n", 1)[0]
    rows = {}
    for line in table.splitlines()[2:]:
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        names = re.findall(r"`([^`]+)`", cells[0])
        defaults = [d.strip() for d in cells[2].split(",")]
        for i, name in enumerate(names):
            rows[name] = (cells[1], defaults[i] if len(defaults) == len(names) else cells[2])
    return rows


def number(text: str) -> float:
    return float(text.replace("\u2212", "-"))


SPECS = list(condition_specs(58)) + list(STREAM)
ROWS = readme_rows()
DEFAULTS = read_parameters(None)[0]


@pytest.mark.parametrize("spec", SPECS, ids=lambda s: s.name)
def test_every_parameter_is_in_the_readme_as_the_spec_says(spec):
    assert spec.name in ROWS, f"the README's parameter table has no row for {spec.name}"
    rng, default = ROWS[spec.name]
    if spec.read_only:
        assert rng == "read-only", (spec.name, rng)
    elif spec.choices:
        assert [c.strip() for c in rng.split(",")] == list(spec.choices), (spec.name, rng)
    elif spec.type is bool:
        assert rng == "bool", (spec.name, rng)
    else:
        low, high = (number(x) for x in rng.split("\u2013"))
        assert (low, high) == pytest.approx((spec.low, spec.high), rel=1e-9), (spec.name, rng)
    want = default_of(spec, DEFAULTS)
    if isinstance(want, bool):
        assert default == str(want).lower(), (spec.name, default)
    elif isinstance(want, (int, float)):
        assert number(default) == pytest.approx(want), (spec.name, default)
    else:
        assert default.strip('"') == want, (spec.name, default)


def test_the_readme_table_names_no_parameter_that_does_not_exist():
    known = {s.name for s in SPECS} | {"geometry.*", "model.*", "sampling.*"}
    assert set(ROWS) <= known, set(ROWS) - known
