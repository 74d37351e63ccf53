"""Scenarios: condition changes scheduled in simulated time (no rclpy).

A scenario file is YAML::

    # severity 0 -> 0.5 -> 1.0 over a run
    scenario:
      - {time: 0.0,  severity: 0.0}
      - {time: 20.0, severity: 0.5}
      - {time: 40.0, severity: 1.0, friction_model: coulomb}

Keys other than ``time`` [s] are condition parameters in the units of the
parameters file (``speed_rpm``, ``viscosity_mpas``...). A change at time t
takes effect exactly at sample ``ceil(t * sample_rate)``, so a detector can be
scored against a known onset.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

from ..errors import GearSimError
from ..parameters import CONDITION_KEYS
from ..physics.model import Condition
from ..physics.stream import ScheduledChange
from .errors import ConfigError
from .files import read_yaml

#: one step of a scenario: (time [s], condition changes in parameter units)
ScenarioStep = ScheduledChange


class Scenario:
    def __init__(self, steps: list[ScenarioStep], source: str = "<scenario>") -> None:
        self.steps = sorted(steps, key=lambda s: s.time)
        self.source = source

    @classmethod
    def load(cls, path: str | os.PathLike[str], base: Condition) -> Scenario:
        """Read and validate a scenario file against the starting condition."""
        path = Path(path)
        doc = read_yaml(path, "scenario")
        items = doc.get("scenario") if isinstance(doc, dict) else None
        if not isinstance(items, list) or not items:
            raise ConfigError(f"{path}: expected a non-empty list under 'scenario:'")
        steps, cond = [], base
        for i, item in enumerate(items):
            if not isinstance(item, dict) or "time" not in item:
                raise ConfigError(f"{path}: step {i + 1} needs a 'time' and condition keys")
            changes = {k: v for k, v in item.items() if k != "time"}
            unknown = sorted(set(changes) - set(CONDITION_KEYS))
            if unknown:
                raise ConfigError(f"{path}: step {i + 1}: unknown key {unknown[0]!r}; "
                                  "known: time, " + ", ".join(CONDITION_KEYS))
            t = item["time"]
            if not isinstance(t, (int, float)) or isinstance(t, bool) or not t >= 0 \
                    or not math.isfinite(t):
                raise ConfigError(f"{path}: step {i + 1}: time = {t!r} must be a number >= 0")
            try:
                cond = cond.with_engineering(**changes)       # validates every value
            except GearSimError as e:
                raise ConfigError(f"{path}: step {i + 1}: {e}") from None
            steps.append(ScenarioStep(float(t), changes))
        return cls(steps, str(path))
