"""Labelled datasets: many simulated cases from one YAML spec, on Dask (``gear-sim dataset``).

A spec (YAML) gives a grid and/or a seeded random design over the condition
parameters, a scenario template (a fault onset at a random time, or a
severity growing after it), the duration of each case, the channels and the
output formats. :func:`load_spec` validates all of it before anything runs
(one-line errors naming the key, the value and what is allowed) and expands
it into *rows*: one plain dict per case that holds everything its data
depend on (the model parameters, the condition, the seed, the sample indices
of the scheduled changes...). A case's files depend on its row only, never
on the worker or the order; its file name carries the row's hash.

:func:`run_case` (on a worker) integrates one row with the physics core
(no ROS, no DDS) and writes ``case-<hash>.mcap`` (the simulator's topics, as a
pipeline recording has them, encoded by :mod:`gear_sim_ros.recording.encode`),
optionally ``.npz`` / ``.parquet`` of the channels, each first as ``.part``
then renamed. :func:`run_plan` runs the rows through :mod:`.engine` (a local
Dask cluster or an existing one), skips the complete cases of an earlier run
(hash of the row and sha256 of each file), journals each finished case, and
writes ``manifest.parquet`` and ``manifest.csv``. :func:`load` reads a dataset
back: the manifest as a table, each case's columns as numpy arrays.

Time in a case: sample 0 is the first recorded sample (after ``settle_s`` of
unrecorded settling); stamps, ``log_time`` and ``publish_time`` are
``index / sample_rate`` from there; every sample index in the manifest and the
condition topic counts from there.
"""

from __future__ import annotations

import contextlib
import csv
import functools
import hashlib
import itertools
import json
import math
import os
import shutil
import socket
import sys
import threading
import time
import zipfile
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from .. import __version__
from ..errors import GearSimError, ParameterError
from ..parameters import (
    STREAM,
    ParamSpec,
    allowed_text,
    condition_specs,
)
from ..physics.stream import condition_columns
from ..table import ACC_COLUMNS, FORMAT_VERSION, stamp_ns, units_document
from .engine import Engine, EngineError, sigint_ignored

#: version of the spec and of the manifest's layout
DATASET_FORMAT = 1
#: the simulator's ground-truth topic's columns (the truth but the angles)
TRUTH_COLUMNS = ("pinion_speed", "gear_speed", "mesh_force", "transmission_error",
                 "mesh_stiffness", "friction_force")
VIBRATION_COLUMNS = ACC_COLUMNS + ("pinion_angle", "gear_angle")
#: every column a case can give (``channels``); the default: the vibration table
CHANNELS = VIBRATION_COLUMNS + TRUTH_COLUMNS
FORMATS = ("mcap", "npz", "parquet")
COMPRESSIONS = ("zstd", "lz4", "none")
SCENARIOS = ("onset", "growth", "none")
DISTRIBUTIONS = ("uniform", "loguniform", "integers", "choice")
#: at most this many cases in one spec
MAX_CASES = 100_000
MANIFEST = "manifest.parquet"
MANIFEST_CSV = "manifest.csv"
JOURNAL = ".journal.jsonl"
LOCK = ".lock"
SPEC_COPY = "spec.yaml"
#: topics of a case file: the simulator node's (absolute names, as the recorder stores them)
TOPIC_VIBRATION = "/gearbox/vibration"
TOPIC_TRUTH = "/gearbox/ground_truth"
TOPIC_CONDITION = "/gearbox/condition"
TOPIC_END = "/gearbox/stream_end"
TOPIC_UNITS = "/gearbox/units"
TOPIC_CLOCK = "/clock"
#: zstd level of the case files' chunks: the fast level -3 compresses the simulated signals
#: about twice as fast as the recorder's level 3, for files about 5 % larger (README,
#: "Datasets")
ZSTD_LEVEL = -3
#: samples integrated per call of the physics (blocks are cut from it): one call per
#: 512-sample block would cost a tenth of the integration in Python overhead
CHUNK_SAMPLES = 8192

_SPEC_BY_NAME = {s.name: s for s in STREAM}
SEED = _SPEC_BY_NAME["seed"]
DURATION = ParamSpec("duration_s", float, "simulated seconds recorded per case", 0.0, 1e5,
                     unit="s", low_open=True)
SETTLE = _SPEC_BY_NAME["settle_s"]
BLOCK = _SPEC_BY_NAME["block_size"]


class DatasetError(GearSimError, ValueError):
    """A bad spec, an unusable output folder, too little disk space: one line."""


# --- the spec ---------------------------------------------------------------------------
TOP_KEYS = ("version", "seed", "duration_s", "settle_s", "block_size", "frame_id",
            "parameters_file", "channels", "formats", "compression", "base", "grid", "random",
            "scenario", "profile")


@dataclass
class DatasetSpec:
    """A validated spec: its settings and the expanded rows (one per case)."""

    source: str
    rows: list
    text: str = ""                       # the spec file's text (copied into the dataset)
    settings: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.rows)


class _Spec:
    """Checks one spec document; every failure is a DatasetError naming the key."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, key: str, value: Any, allowed: str) -> NoReturn:
        raise DatasetError(f"{self.source}: {ParameterError(key, value, allowed)}")

    def unknown(self, where: str, keys: Iterable[Any], known: Sequence[str]) -> None:
        extra = [k for k in keys if k not in known]
        if extra:
            name = f"{where}.{extra[0]}" if where else str(extra[0])
            raise DatasetError(f"{self.source}: unknown key {name!r}; known"
                               + (f" in {where}" if where else "") + ": " + ", ".join(known))

    def mapping(self, key: str, value: Any) -> dict:
        if value is None:
            return {}
        if not isinstance(value, dict):
            self.fail(key, value, "a mapping (key: value) is needed")
        return value

    def number(self, spec: ParamSpec, value: Any, key: str) -> float:
        try:
            return spec.check(value)
        except ParameterError as e:
            self.fail(key, e.value, e.allowed)

    def param(self, spec: ParamSpec, value: Any, key: str) -> Any:
        """A condition value (or seed) as its type, checked against its range."""
        if spec.choices:
            if not isinstance(value, str) or value not in spec.choices:
                self.fail(key, value, allowed_text(spec))
            return value
        if spec.type is str:
            if not isinstance(value, str):
                self.fail(key, value, "a string is needed")
            return value
        v = self.number(spec, value, key)
        return int(v) if spec.type is int else float(v)

    def choice_list(self, key: str, value: Any, choices: Sequence[str],
                    default: Sequence[str]) -> list:
        if value is None:
            return list(default)
        if isinstance(value, str):
            value = [value]
        if not isinstance(value, list) or not value:
            self.fail(key, value, "a non-empty list of " + ", ".join(choices))
        for i, v in enumerate(value):
            if v not in choices:
                self.fail(f"{key}[{i}]", v, "one of " + ", ".join(choices))
        if len(set(value)) != len(value):
            self.fail(key, value, "each entry once")
        return list(value)

    def pair(self, key: str, value: Any, spec: ParamSpec) -> tuple:
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            self.fail(key, value, "a pair [low, high] is needed")
        lo = self.param(spec, value[0], f"{key}[0]")
        hi = self.param(spec, value[1], f"{key}[1]")
        if hi < lo:
            self.fail(key, list(value), "low <= high is needed")
        return lo, hi


def load_spec(path: str | os.PathLike) -> DatasetSpec:
    """Read and validate a spec file, expand it into rows (DatasetError on any fault)."""
    import yaml
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DatasetError(f"{p}: no such spec file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise DatasetError(f"{p}: cannot read it ({getattr(e, 'strerror', None) or e})") \
            from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise DatasetError(f"{p}: not valid YAML ({str(e).splitlines()[0]})") from None
    return parse_spec(doc, str(p), base_dir=p.parent, text=text)


def parse_spec(doc: Any, source: str = "<spec>", base_dir: str | os.PathLike | None = None,
               text: str = "") -> DatasetSpec:
    """Validate a spec given as a mapping and expand it (see the README, "Datasets")."""
    from ..config import ConfigError, load_config, merge, read_parameters
    s = _Spec(source)
    if not isinstance(doc, dict):
        raise DatasetError(f"{source}: a mapping of spec keys is needed at the top (known: "
                           + ", ".join(TOP_KEYS) + ")")
    s.unknown("", doc, TOP_KEYS)
    version = doc.get("version", DATASET_FORMAT)
    if version != DATASET_FORMAT:
        s.fail("version", version, f"{DATASET_FORMAT} (the spec format this gear_sim_ros "
               "reads)")
    master_seed = int(s.number(SEED, doc.get("seed", 0), "seed"))
    duration = float(s.number(DURATION, doc.get("duration_s", 20.0), "duration_s"))
    settle = float(s.number(SETTLE, doc.get("settle_s", SETTLE.default), "settle_s"))
    block = int(s.number(BLOCK, doc.get("block_size", BLOCK.default), "block_size"))
    frame_id = doc.get("frame_id", "gearbox")
    if not isinstance(frame_id, str) or not frame_id:
        s.fail("frame_id", frame_id, "a non-empty string is needed")
    channels = s.choice_list("channels", doc.get("channels"), CHANNELS, VIBRATION_COLUMNS)
    formats = s.choice_list("formats", doc.get("formats"), FORMATS, ["mcap"])
    if "mcap" not in formats:
        s.fail("formats", formats, "mcap is always written (the labelled recording every "
               "tool reads); add npz and/or parquet to it")
    formats = [f for f in FORMATS if f in formats]
    compression = doc.get("compression", "zstd")
    if compression not in COMPRESSIONS:
        s.fail("compression", compression, "one of " + ", ".join(COMPRESSIONS))

    # the model: the shipped parameters file, under the spec's own if it names one
    pfile = doc.get("parameters_file")
    try:
        values, _ = read_parameters(None)
        if pfile is not None:
            if not isinstance(pfile, str):
                s.fail("parameters_file", pfile, "a file name is needed")
            ppath = Path(pfile)
            if not ppath.is_absolute() and base_dir is not None:
                ppath = Path(base_dir) / ppath
            user, _ = read_parameters(ppath)
            values = merge(values, user)
            cfg = load_config(ppath)
        else:
            cfg = load_config()
    except ConfigError as e:
        raise DatasetError(f"{source}: parameters_file: {e}") from None
    parameters = {g: values[g] for g in ("geometry", "model", "sampling")}
    fs = cfg.params.sample_rate
    samples = int(round(duration * fs))
    if samples < 1:
        s.fail("duration_s", duration, f"at least one sample ({1 / fs:g} s) is needed")
    specs = {sp.name: sp for sp in condition_specs(cfg.params.geometry.teeth_pinion)}
    specs["seed"] = SEED
    # the file's own values (engineering units as written; describe() would give them
    # back through SI, 1500.0000000000002 rpm), the model's defaults for the others
    base = {k: values.get(k, v) for k, v in cfg.condition.describe().items()}
    for k in list(base):
        base[k] = s.param(specs[k], base[k], f"parameters_file {k}")

    given = s.mapping("base", doc.get("base"))
    s.unknown("base", given, tuple(specs))
    seed_fixed = None
    for k, v in given.items():
        if k == "seed":
            seed_fixed = s.param(SEED, v, "base.seed")
        else:
            base[k] = s.param(specs[k], v, f"base.{k}")

    grid = s.mapping("grid", doc.get("grid"))
    s.unknown("grid", grid, tuple(specs))
    axes = []
    for k, v in grid.items():
        if isinstance(v, dict):
            v = _linspace(s, f"grid.{k}", v, specs[k])
        if not isinstance(v, list) or not v:
            s.fail(f"grid.{k}", v, "a non-empty list of values (or {linspace: [low, high, "
                   "count]})")
        vals = [s.param(specs[k], x, f"grid.{k}[{i}]") for i, x in enumerate(v)]
        if len(set(vals)) != len(vals):
            s.fail(f"grid.{k}", v, "each value once (a repeated value gives identical cases)")
        axes.append((k, vals))
    grid_cases = math.prod(len(v) for _, v in axes)
    if grid_cases > MAX_CASES:
        s.fail("grid", f"{grid_cases} combinations", f"at most {MAX_CASES} cases")

    rnd = s.mapping("random", doc.get("random"))
    s.unknown("random", rnd, ("cases", "params"))
    draws, dists = 1, {}
    if rnd:
        draws = int(s.number(ParamSpec("random.cases", int, "", 1, MAX_CASES),
                             rnd.get("cases", 1), "random.cases"))
        params = s.mapping("random.params", rnd.get("params"))
        s.unknown("random.params", params, tuple(specs))
        for k, v in params.items():
            if k in grid:
                s.fail(f"random.params.{k}", v, "a parameter is on the grid or drawn, not "
                       "both")
            dists[k] = _distribution(s, f"random.params.{k}", v, specs[k])
    if grid_cases * draws > MAX_CASES:
        s.fail("random.cases", draws, f"at most {MAX_CASES} cases in all (the grid has "
               f"{grid_cases} points)")

    scen = _scenario(s, doc.get("scenario", "onset"), duration, fs)
    profile = _profile(s, doc.get("profile"), duration, specs)

    rows: list[dict] = []
    seen: dict[str, int] = {}
    for combination in itertools.product(*[[(k, v) for v in vals] for k, vals in axes]):
        point = dict(combination)
        point_key = _int_hash(_canonical(point))
        for draw in range(draws):
            cond = dict(base)
            cond.update({k: v for k, v in point.items() if k != "seed"})
            seed = point.get("seed", seed_fixed)
            for k, dist in dists.items():
                # one stream per parameter: adding a parameter to the design, or a
                # value to the grid, leaves the other draws as they were
                v = _draw(dist, np.random.default_rng(
                    [master_seed, point_key, draw, _int_hash(k)]))
                if k == "seed":
                    seed = int(v)
                else:
                    cond[k] = s.param(specs[k], v, f"random.params.{k}")
            if seed is None:
                seed = int(np.random.default_rng(
                    [master_seed, point_key, draw, _int_hash("seed")]).integers(0, 2 ** 31))
            onset_rng = np.random.default_rng([master_seed, point_key, draw,
                                               _int_hash("onset")])
            initial, changes = _schedule(s, scen, cond, onset_rng, fs, samples)
            if profile:
                # its own stream: a spec without a profile keeps its rows as they were
                changes = _with_profile(profile, changes, np.random.default_rng(
                    [master_seed, point_key, draw, _int_hash("profile")]), fs)
            row = {"format": DATASET_FORMAT, "gear_sim_ros": __version__,
                   "parameters": parameters, "condition": cond, "initial": initial,
                   "seed": seed, "scenario": scen["kind"], "changes": changes,
                   "duration_s": duration, "samples": samples, "sample_rate_hz": fs,
                   "settle_s": settle, "block_size": block, "frame_id": frame_id,
                   "channels": channels, "formats": formats, "compression": compression}
            h = row_hash(row)
            if h in seen:
                raise DatasetError(f"{source}: cases {seen[h]} and {len(rows)} are identical "
                                   f"({_describe(cond, seed)}): give each case its own seed "
                                   "or values")
            seen[h] = len(rows)
            rows.append(row)
    settings = {"seed": master_seed, "duration_s": duration, "settle_s": settle,
                "block_size": block, "channels": channels, "formats": formats,
                "compression": compression, "scenario": scen, "sample_rate_hz": fs}
    return DatasetSpec(source, rows, text, settings)


def _linspace(s: _Spec, key: str, v: dict, spec: ParamSpec) -> list:
    s.unknown(key, v, ("linspace",))
    a: Any = v.get("linspace")
    if not isinstance(a, list) or len(a) != 3:
        s.fail(key, v, "{linspace: [low, high, count]}")
    n = int(s.number(ParamSpec(f"{key}.linspace[2]", int, "", 1, MAX_CASES), a[2],
                     f"{key}.linspace[2]"))
    if spec.type is not float:
        s.fail(key, v, "linspace is for a real-valued parameter; give a list")
    lo, hi = s.pair(key + ".linspace", a[:2], spec)
    return [float(x) for x in np.linspace(lo, hi, n)]


def _distribution(s: _Spec, key: str, v: Any, spec: ParamSpec) -> tuple:
    if not isinstance(v, dict) or len(v) != 1:
        s.fail(key, v, "one of {uniform: [low, high]}, {loguniform: [low, high]}, "
               "{integers: [low, high]}, {choice: [values]}")
    (kind, arg), = v.items()
    if kind not in DISTRIBUTIONS:
        s.fail(key, v, "a distribution: " + ", ".join(DISTRIBUTIONS))
    k = f"{key}.{kind}"
    if kind == "choice":
        if not isinstance(arg, list) or not arg:
            s.fail(k, arg, "a non-empty list of values")
        return ("choice", [s.param(spec, x, f"{k}[{i}]") for i, x in enumerate(arg)])
    if spec.type is str:
        s.fail(key, v, f"{spec.name} takes {{choice: [...]}} of " + ", ".join(spec.choices))
    if kind == "integers" and spec.type is not int:
        s.fail(key, v, f"{spec.name} is real-valued: uniform or loguniform")
    if kind in ("uniform", "loguniform") and spec.type is int:
        s.fail(key, v, f"{spec.name} is an integer: integers or choice")
    lo, hi = s.pair(k, arg, spec)
    if kind == "loguniform" and not lo > 0:
        s.fail(f"{k}[0]", lo, "must be > 0 for loguniform")
    return (kind, lo, hi)


def _draw(dist: tuple, rng: np.random.Generator) -> Any:
    kind = dist[0]
    if kind == "choice":
        return dist[1][int(rng.integers(0, len(dist[1])))]
    lo, hi = dist[1], dist[2]
    if kind == "integers":
        return int(rng.integers(lo, hi, endpoint=True))
    if kind == "loguniform":
        return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
    return float(rng.uniform(lo, hi))


def _scenario(s: _Spec, v: Any, duration: float, fs: float) -> dict:
    if isinstance(v, str) or v is None:
        v = {"kind": v or "none"}
    if not isinstance(v, dict):
        s.fail("scenario", v, "one of " + ", ".join(SCENARIOS) + ", or a mapping with kind")
    kind = v.get("kind", "onset")
    if kind not in SCENARIOS:
        s.fail("scenario.kind", kind, "one of " + ", ".join(SCENARIOS))
    known = {"none": ("kind",), "onset": ("kind", "onset_s"),
             "growth": ("kind", "onset_s", "start_severity", "growth_s", "steps")}[kind]
    s.unknown("scenario", v, known)
    out = {"kind": kind}
    if kind == "none":
        return out
    # default: the middle half of the case (5-15 s of the default 20 s)
    window = ParamSpec("scenario.onset_s", float, "", 0.0, duration, low_open=True)
    lo, hi = s.pair("scenario.onset_s", v.get("onset_s", [duration / 4, 3 * duration / 4]),
                    window)
    if hi >= duration:
        s.fail("scenario.onset_s", [lo, hi], f"the onset must fall inside the case: high < "
               f"duration_s ({duration:g})")
    out["onset_s"] = [lo, hi]
    if kind == "growth":
        sev = ParamSpec("scenario.start_severity", float, "", 0.0, 1.0)
        out["start_severity"] = float(s.number(sev, v.get("start_severity", 0.1),
                                               "scenario.start_severity"))
        g = float(s.number(ParamSpec("scenario.growth_s", float, "", 0.0, 1e5, low_open=True),
                           v.get("growth_s", duration / 8), "scenario.growth_s"))
        if hi + g >= duration:
            s.fail("scenario.growth_s", g, f"the growth must end inside the case: onset_s "
                   f"high ({hi:g}) + growth_s < duration_s ({duration:g})")
        out["growth_s"] = g
        out["steps"] = int(s.number(ParamSpec("scenario.steps", int, "", 1, 1000),
                                    v.get("steps", 10), "scenario.steps"))
        if g / out["steps"] < 1 / fs:
            s.fail("scenario.steps", out["steps"], f"at most growth_s x sample rate "
                   f"({int(g * fs)}) steps")
    return out


def _profile(s: _Spec, v: Any, duration: float, specs: dict) -> dict | None:
    """A speed-profile template: ``{start_s: [lo, hi], to_rpm: [lo, hi], ramp_s: [lo, hi]}``
    (each a value or a range drawn per case): at ``start_s`` the set point ramps to
    ``to_rpm`` over ``ramp_s`` (a run-up or a coast-down)."""
    if v is None:
        return None
    if not isinstance(v, dict):
        s.fail("profile", v, "a mapping with start_s, to_rpm and ramp_s")
    s.unknown("profile", v, ("start_s", "to_rpm", "ramp_s"))
    out = {}
    for key, spec in (("start_s", ParamSpec("profile.start_s", float, "", 0.0, duration,
                                            low_open=True)),
                      ("to_rpm", ParamSpec("profile.to_rpm", float, "", specs["speed_rpm"].low,
                                           specs["speed_rpm"].high)),
                      ("ramp_s", ParamSpec("profile.ramp_s", float, "",
                                           specs["speed_ramp_s"].low,
                                           specs["speed_ramp_s"].high))):
        if key not in v:
            s.fail(f"profile.{key}", None, "is needed")
        x = v[key]
        out[key] = s.pair(f"profile.{key}", x if isinstance(x, list) else [x, x], spec)
    if out["start_s"][1] >= duration:
        s.fail("profile.start_s", out["start_s"], f"must fall inside the case (< duration_s "
               f"{duration:g})")
    return out


def _with_profile(profile: dict, changes: list, rng: np.random.Generator, fs: float) -> list:
    """The case's changes with the profile's ramp merged in (drawn from ``rng``)."""
    draw = {k: float(rng.uniform(lo, hi)) if hi > lo else float(lo)
            for k, (lo, hi) in sorted(profile.items())}
    k = int(math.ceil(draw["start_s"] * fs - 1e-9))
    ramp = {"speed_rpm": draw["to_rpm"], "speed_ramp_s": draw["ramp_s"]}
    merged = {int(i): dict(ch) for i, ch in changes}
    merged.setdefault(k, {}).update(ramp)
    return [[i, merged[i]] for i in sorted(merged)]


def _schedule(s: _Spec, scen: dict, cond: dict, rng: np.random.Generator, fs: float,
              samples: int) -> tuple[dict, list]:
    """(initial condition changes, [[sample index, changes], ...]) of one case."""
    if scen["kind"] == "none" or cond["severity"] == 0:
        return {}, []               # stationary, or a healthy case: no fault appears
    lo, hi = scen["onset_s"]
    t0 = float(rng.uniform(lo, hi)) if hi > lo else lo
    k0 = int(math.ceil(t0 * fs - 1e-9))
    final = cond["severity"]
    if scen["kind"] == "onset":
        return {"severity": 0.0}, [[k0, {"severity": final}]]
    start = scen["start_severity"]
    if start > final:
        s.fail("scenario.start_severity", start, f"must be <= the severity of every faulty "
               f"case (a case has {final:g})")
    steps, g = scen["steps"], scen["growth_s"]
    changes: list[list[Any]] = [[k0, {"severity": start}]]
    for i in range(1, steps + 1):
        k = k0 + int(round(i * g / steps * fs))
        changes.append([k, {"severity": start + (final - start) * i / steps}])
    if changes[-1][0] >= samples:
        s.fail("scenario.growth_s", scen["growth_s"], "the growth must end inside the case "
               f"(its last step falls on sample {changes[-1][0]} of {samples})")
    return {"severity": 0.0}, changes


def _canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _int_hash(obj: Any) -> int:
    return int.from_bytes(hashlib.sha256(str(obj).encode()).digest()[:8], "little")


def row_hash(row: dict) -> str:
    """sha256 (hex) of a row's canonical JSON: what a resumed run compares."""
    return hashlib.sha256(_canonical(row).encode()).hexdigest()


def case_id(row_or_hash: str | dict) -> str:
    h = row_or_hash if isinstance(row_or_hash, str) else row_hash(row_or_hash)
    return f"case-{h[:16]}"


def _describe(cond: dict, seed: int) -> str:
    return ", ".join(f"{k} {v}" for k, v in cond.items()) + f", seed {seed}"


def file_names(row: dict) -> dict:
    cid = case_id(row)
    return {f: f"{cid}.{f}" for f in row["formats"]}


# --- one case (runs on a worker: no ROS, no client state) --------------------------------
def warm_up() -> None:
    """Run a case of a few blocks in a temporary folder: the integrator compiled (or
    loaded from numba's cache) and every module a case needs imported, in this
    process, before its first real case."""
    import tempfile
    spec = parse_spec({"duration_s": 0.05, "settle_s": 0.0, "scenario": "none"}, "<warm-up>")
    with tempfile.TemporaryDirectory(prefix="gear_sim_warm_") as tmp:
        run_case(spec.rows[0], tmp)


@functools.lru_cache(maxsize=1)
def channel_qos() -> dict:
    """``offered_qos_profiles`` of each topic: the simulator node's publishers'."""
    from ..recording.writer import qos_profile, qos_yaml
    stream = qos_yaml(qos_profile(depth=200))
    latched = qos_yaml(qos_profile(depth=1, durability="transient_local"))
    return {TOPIC_UNITS: latched, TOPIC_CONDITION: qos_yaml(qos_profile(
        depth=100, durability="transient_local")), TOPIC_VIBRATION: stream,
        TOPIC_TRUTH: stream, TOPIC_END: latched,
        TOPIC_CLOCK: qos_yaml(qos_profile(depth=1, reliability="best_effort"))}


TOPIC_TYPES = {TOPIC_UNITS: "std_msgs/msg/String", TOPIC_CONDITION: "sensor_msgs/msg/PointCloud2",
               TOPIC_VIBRATION: "sensor_msgs/msg/PointCloud2",
               TOPIC_TRUTH: "sensor_msgs/msg/PointCloud2",
               TOPIC_END: "sensor_msgs/msg/PointCloud2", TOPIC_CLOCK: "rosgraph_msgs/msg/Clock"}


class _HashingFile:
    """A binary file that hashes what is written to it (the MCAP writer only writes,
    tells and flushes)."""

    def __init__(self, path: Path):
        self.f = open(path, "wb")
        self.h = hashlib.sha256()
        self.pos = 0

    def write(self, b: bytes) -> int:
        self.h.update(b)
        n = self.f.write(b)
        self.pos += len(b)
        return n

    def tell(self) -> int:
        return self.pos

    def flush(self) -> None:
        self.f.flush()

    def close(self) -> None:
        self.f.close()


class _ZstdLevel:
    """Stands in for the ``zstandard`` module inside ``mcap.writer``: its Writer
    compresses each chunk with ``zstandard.compress(data)`` (level 3) and takes no
    level. Inside :func:`_zstd_level` this thread's chunks use the level given;
    everywhere else the original call runs, unchanged."""

    def __init__(self, module: Any) -> None:
        self._module = module
        self._local = threading.local()

    def __getattr__(self, name: str) -> Any:
        return getattr(self._module, name)

    def compress(self, data: bytes, *args: Any, **kwargs: Any) -> bytes:
        c = getattr(self._local, "compressor", None)
        if c is None or args or kwargs:
            return self._module.compress(data, *args, **kwargs)
        return c.compress(data)


@contextlib.contextmanager
def _zstd_level(level: int) -> Iterator[None]:
    import mcap.writer as mw
    z: Any = getattr(mw, "zstandard", None)
    if z is None or not hasattr(z, "ZstdCompressor"):
        yield                   # another mcap version: its own level, still one per install
        return
    if not isinstance(z, _ZstdLevel):
        z = _ZstdLevel(z)
        setattr(mw, "zstandard", z)
    z._local.compressor = z._module.ZstdCompressor(level=level)
    try:
        yield
    finally:
        z._local.compressor = None


def sha256_file(path: str | os.PathLike) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _write_npz(path: Path, columns: dict) -> None:
    """``np.savez`` with fixed entry times, so the same columns give the same bytes."""
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_STORED, allowZip64=True) as z:
        for name, arr in columns.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            with z.open(info, "w", force_zip64=True) as g:
                np.lib.format.write_array(g, np.ascontiguousarray(arr), allow_pickle=False)


def _write_parquet(path: Path, columns: dict) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq
    pq.write_table(pa.table(columns), path, compression="zstd")


class CaseSimulation:
    """The physics of one row, in chunks: what :func:`run_case` writes, and what the
    benchmark's plain loop integrates (the same calls). ``integrate_s``: the time
    spent in the physics so far."""

    def __init__(self, row: dict, fast_path: bool = True):
        from ..config import parse_parameters
        from ..physics.simulator import GearboxSimulator
        from ..physics.stream import ScheduledChange, VibrationStream
        self.row = row
        cfg = parse_parameters({**row["parameters"], **row["condition"], **row["initial"],
                                "seed": row["seed"]}, f"case {case_id(row)}")
        self.fs = fs = cfg.params.sample_rate
        if fs != row["sample_rate_hz"]:
            raise DatasetError(f"sample rate {fs} differs from the row's "
                               f"{row['sample_rate_hz']}")
        geo = cfg.params.geometry
        self.teeth = (geo.teeth_pinion, geo.teeth_gear)
        t = time.perf_counter()
        sim = GearboxSimulator(cfg.params, cfg.condition, seed=row["seed"], fast_path=fast_path)
        self.settle = int(round(row["settle_s"] * fs))
        sim.advance(self.settle)
        self.sim = sim
        self._loss0 = getattr(sim, "contact_loss_samples", 0)
        self.stream = VibrationStream(sim, [ScheduledChange((self.settle + k) / fs, ch)
                                            for k, ch in row["changes"]])
        self.integrate_s = time.perf_counter() - t
        bs = int(row["block_size"])
        self.chunk = bs * max(1, CHUNK_SAMPLES // bs)

    @property
    def contact_loss_samples(self) -> int:
        """Recorded samples with a negative mesh force (the model's validity ends
        there: it does not let the teeth separate); -1 where the physics does not say."""
        n = getattr(self.sim, "contact_loss_samples", None)
        return -1 if n is None else int(n - self._loss0)

    def chunks(self) -> Iterator[tuple[int, list, Any]]:
        """Yield ``(start, [(index, condition, coulomb mu) per change], SimBlock)``;
        indices count from the first recorded sample."""
        n_total, done = int(self.row["samples"]), 0
        while done < n_total:
            m = min(self.chunk, n_total - done)
            t = time.perf_counter()
            sb = self.stream.next_block(m)
            self.integrate_s += time.perf_counter() - t
            yield done, [(i - self.settle, c, mu) for i, c, mu in sb.changes], sb.block
            done += m


def integrate_only(row: dict, fast_path: bool = True) -> float:
    """Integrate a row and drop the samples (the benchmark's baseline); wall seconds.
    ``fast_path=False``: RK4 throughout (the kernel as it was before the fast path)."""
    t = time.perf_counter()
    for _ in CaseSimulation(row, fast_path).chunks():
        pass
    return time.perf_counter() - t


def run_case(row: dict, out_dir: str) -> dict:
    """Simulate one row into ``out_dir``: its files (``.part`` first, then renamed),
    their sha256 and sizes, and where the time went. Raises on any failure, and leaves
    no file of the case behind then."""
    from mcap.writer import CompressionType, Writer

    from ..recording.encode import (
        DEFINITIONS,
        clock_cdr,
        float_table_encoder,
        string_cdr,
        table_cdr,
    )
    t_start = time.perf_counter()
    h = row_hash(row)
    out = Path(out_dir)
    names = file_names(row)
    parts = {f: out / (n + ".part") for f, n in names.items()}
    try:
        case = CaseSimulation(row)
        fs, teeth = case.fs, case.teeth
        frame, bs, n_total = row["frame_id"], int(row["block_size"]), int(row["samples"])
        keep = [c for c in row["channels"]] if len(row["formats"]) > 1 else []
        kept = {c: np.empty(n_total, np.float32) for c in keep}
        vib_enc = float_table_encoder(VIBRATION_COLUMNS, frame)
        truth_enc = float_table_encoder(TRUTH_COLUMNS, frame)
        comp = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
                "none": CompressionType.NONE}[row["compression"]]
        stream_file = _HashingFile(parts["mcap"])
        with contextlib.ExitStack() as stack:
            stack.callback(stream_file.close)
            stack.enter_context(_zstd_level(ZSTD_LEVEL))
            w = Writer(stream_file, compression=comp)  # type: ignore[arg-type]
            w.start(profile="ros2", library=f"gear_sim_ros {__version__}")
            qos, ids, seq = channel_qos(), {}, {}
            schema_ids = {}
            for topic, type_name in TOPIC_TYPES.items():
                if type_name not in schema_ids:
                    schema_ids[type_name] = w.register_schema(
                        name=type_name, encoding="ros2msg",
                        data=DEFINITIONS[type_name].encode())
                ids[topic] = w.register_channel(topic=topic, message_encoding="cdr",
                                                schema_id=schema_ids[type_name],
                                                metadata={"offered_qos_profiles": qos[topic]})
                seq[topic] = 0

            def put(topic: str, data: bytes, t_ns: int) -> None:
                w.add_message(channel_id=ids[topic], log_time=t_ns, publish_time=t_ns,
                              data=data, sequence=seq[topic])
                seq[topic] += 1

            w.add_metadata("gear_sim_ros.dataset", {"case_id": case_id(h), "row_hash": h,
                                                    "row": _canonical(row)})
            put(TOPIC_UNITS, string_cdr(json.dumps(units_document(__version__),
                                                   sort_keys=True)), 0)
            blocks, applied, mu_used = 0, [], float("nan")
            for done, changes, b in case.chunks():
                m = b.n
                for k, cond, mu in changes:
                    if k > 0:
                        applied.append(k)
                    mu_used = mu
                    put(TOPIC_CONDITION, table_cdr(condition_columns(cond, k, fs, mu, teeth),
                                                   stamp_ns(k, fs), frame), stamp_ns(k, fs))
                # by name, as the simulator node packs them (float32 rows)
                vib = np.empty((m, len(VIBRATION_COLUMNS)), "<f4")
                for j, c in enumerate(VIBRATION_COLUMNS):
                    vib[:, j] = b.column(c)
                truth = np.empty((m, len(TRUTH_COLUMNS)), "<f4")
                for j, c in enumerate(TRUTH_COLUMNS):
                    truth[:, j] = b.column(c)
                for c in keep:
                    src = vib[:, VIBRATION_COLUMNS.index(c)] if c in VIBRATION_COLUMNS else \
                        truth[:, TRUTH_COLUMNS.index(c)]
                    kept[c][done:done + m] = src
                for j in range(0, m, bs):
                    r = min(bs, m - j)
                    t_ns = stamp_ns(done + j, fs)
                    put(TOPIC_VIBRATION, vib_enc.encode(t_ns, r, vib[j:j + r].tobytes()), t_ns)
                    put(TOPIC_TRUTH, truth_enc.encode(t_ns, r, truth[j:j + r].tobytes()), t_ns)
                    blocks += 1
                put(TOPIC_CLOCK, clock_cdr(stamp_ns(done + m, fs)), stamp_ns(done + m, fs))
            end = {"blocks": np.array([blocks], np.float64),
                   "first_sample_index": np.array([0.0]),
                   "end_sample_index": np.array([float(n_total)]),
                   "sample_rate_hz": np.array([fs])}
            put(TOPIC_END, table_cdr(end, stamp_ns(n_total, fs), frame), stamp_ns(n_total, fs))
            w.finish()
        want = [k for k, _ch in row["changes"]]
        if applied != want:
            raise DatasetError(f"changes applied at samples {applied}, the row has {want}")
        files = {"mcap": {"file": names["mcap"], "sha256": stream_file.h.hexdigest(),
                          "bytes": stream_file.pos}}
        if "npz" in parts:
            _write_npz(parts["npz"], kept)
        if "parquet" in parts:
            _write_parquet(parts["parquet"], kept)
        for f in row["formats"]:
            if f != "mcap":
                files[f] = {"file": names[f], "sha256": sha256_file(parts[f]),
                            "bytes": parts[f].stat().st_size}
        # the MCAP last: a case whose .mcap exists has every file
        for f in sorted(parts, key=lambda f: f == "mcap"):
            os.replace(parts[f], out / names[f])
    except BaseException:
        for p in parts.values():
            try:
                p.unlink()
            except OSError:
                pass
        raise
    return {"row_hash": h, "files": files, "samples": n_total, "blocks": blocks,
            "coulomb_mu_used": float(mu_used), "integrate_s": case.integrate_s,
            "contact_loss_samples": case.contact_loss_samples,
            "case_s": time.perf_counter() - t_start, "host": socket.gethostname(),
            "pid": os.getpid()}


# --- the client: plan, resume, run, manifest ---------------------------------------------
def free_bytes(path: str | os.PathLike) -> int:
    """Free bytes on the filesystem of ``path`` (or of its nearest existing parent)."""
    p = Path(path).absolute()
    while not p.exists():
        p = p.parent
    return shutil.disk_usage(p).free


def estimate_bytes(row: dict) -> int:
    """An upper bound of a case's files: the data uncompressed, and the messages'
    own bytes (zstd usually saves a little on the accelerations, more on the angles)."""
    n = int(row["samples"])
    blocks = -(-n // int(row["block_size"]))
    mcap = n * 4 * (len(VIBRATION_COLUMNS) + len(TRUTH_COLUMNS)) + blocks * 2 * 400 \
        + (n // CHUNK_SAMPLES + 2) * 100 + len(row["changes"]) * 600 + 64 * 1024
    cols = n * 4 * len(row["channels"]) + 4096
    return mcap + cols * (len(row["formats"]) - 1)


@dataclass
class Plan:
    """What a run will do: rows to run, rows complete from an earlier run, bytes needed."""

    spec: DatasetSpec
    out: Path
    todo: list                   # indices into spec.rows
    complete: dict               # index -> result of the earlier run (verified)
    need_bytes: int
    free_bytes: int
    superseded: list = field(default_factory=list)   # files of cases no longer in the spec
    stale_parts: list = field(default_factory=list)

    def describe(self) -> str:
        n = len(self.spec.rows)
        sim = sum(self.spec.rows[i]["duration_s"] for i in self.todo)
        return (f"{n} case(s) in {self.spec.source}: {len(self.complete)} complete from an "
                f"earlier run, {len(self.todo)} to run ({sim:g} s simulated, about "
                f"{_size(self.need_bytes)} on disk; {_size(self.free_bytes)} free in "
                f"{self.out})")


def _size(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if abs(n) < 1000 or unit == "TB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000.0
    return f"{n:.1f} TB"


def _read_known(out: Path) -> dict:
    """row_hash -> result, from an earlier run's manifest and journal (the journal's
    lines are newer; a torn last line of a killed run is skipped)."""
    known = {}
    m = out / MANIFEST
    if m.is_file():
        try:
            import pyarrow.parquet as pq
            for r in pq.read_table(m).to_pylist():
                if r.get("status") == "ok" and r.get("result"):
                    known[r["row_hash"]] = json.loads(r["result"])
        except Exception:
            pass                        # unreadable: the files are checked anyway
    j = out / JOURNAL
    if j.is_file():
        with open(j, encoding="utf-8", errors="replace") as f:
            for line in f:
                try:
                    r = json.loads(line)
                    known[r["row_hash"]] = r
                except (ValueError, KeyError, TypeError):
                    continue
    return known


def _verified(out: Path, row: dict, h: str, result: dict | None) -> bool:
    if not result or result.get("row_hash") != h:
        return False
    names = file_names(row)
    if set(result.get("files", {})) != set(names):
        return False
    for f, info in result["files"].items():
        p = out / names[f]
        if info.get("file") != names[f] or not p.is_file() or \
                p.stat().st_size != info.get("bytes"):
            return False
    return all(sha256_file(out / names[f]) == info["sha256"]
               for f, info in result["files"].items())


def plan_dataset(spec: DatasetSpec | str | os.PathLike, out: str | os.PathLike) -> Plan:
    """Validate everything and find what is left to do; changes nothing on disk.

    ``spec``: a spec file or a :class:`DatasetSpec`. DatasetError if the output
    cannot be a dataset folder or the disk lacks the space the cases to run need."""
    spec = spec if isinstance(spec, DatasetSpec) else load_spec(spec)
    try:
        import pyarrow  # noqa: F401  (the manifest)
    except ImportError:
        raise DatasetError("gear-sim dataset needs pyarrow (and Dask for more than one "
                           "process): pip install 'gear_sim_ros[dataset]'") from None
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise DatasetError(f"--out {out}: an existing file; a folder is needed")
    if out.is_dir():
        _Lock(out).refuse_if_held()         # before any plan is printed
    complete, todo = {}, []
    hashes = [row_hash(r) for r in spec.rows]
    known = _read_known(out) if out.is_dir() else {}
    for i, (row, h) in enumerate(zip(spec.rows, hashes)):
        if h in known and _verified(out, row, h, known[h]):
            complete[i] = known[h]
        else:
            todo.append(i)
    stale, superseded = [], []
    if out.is_dir():
        stale = sorted(p for p in out.iterdir() if p.name.startswith("case-")
                       and p.name.endswith(".part"))
        wanted = {n for r in spec.rows for n in file_names(r).values()}
        superseded = sorted(p for p in out.iterdir() if p.name.startswith("case-")
                            and p.suffix in (".mcap", ".npz", ".parquet")
                            and p.name not in wanted)
    need = sum(estimate_bytes(spec.rows[i]) for i in todo) + 1_000_000 + 1000 * len(spec.rows)
    # what this run removes or overwrites frees space first
    reclaim = sum(p.stat().st_size for p in stale + superseded if p.exists())
    for i in todo:
        for n in file_names(spec.rows[i]).values():
            if (out / n).is_file():
                reclaim += (out / n).stat().st_size
    free = free_bytes(out)
    if need > free + reclaim:
        raise DatasetError(f"--out {out}: not enough disk space: the {len(todo)} case(s) to "
                           f"run need up to {_size(need)}, the filesystem has {_size(free)} "
                           "free" + (f" (+{_size(reclaim)} this run would free)" if reclaim
                                     else ""))
    return Plan(spec, out, todo, complete, need, free, superseded, stale)


class _Lock:
    """``DIR/.lock`` while a run writes there: a second run on the same folder is
    refused (its clean-up would delete the first one's temporary files)."""

    def __init__(self, out: Path) -> None:
        self.path = out / LOCK
        self.fd: int | None = None

    def __enter__(self) -> "_Lock":
        me = f"{socket.gethostname()} {os.getpid()}"
        for _ in range(2):
            try:
                self.fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
                os.write(self.fd, me.encode())
                return self
            except FileExistsError:
                self.refuse_if_held()
                self.path.unlink(missing_ok=True)        # left by a killed run
        raise DatasetError(f"{self.path}: cannot take the folder's lock")

    def refuse_if_held(self) -> None:
        """DatasetError if a live run holds the folder (a lock of a dead one is stale)."""
        try:
            host, pid = self.path.read_text().split()
        except FileNotFoundError:
            return
        except (OSError, ValueError):
            host, pid = "", "0"
        if host == socket.gethostname() and _alive(int(pid)):
            raise DatasetError(f"{self.path.parent}: another gear-sim dataset run "
                               f"(pid {pid}) is writing to this folder") from None
        if host and host != socket.gethostname():
            raise DatasetError(f"{self.path.parent}: a run on {host} (pid {pid}) "
                               f"holds {self.path}; remove it if that run is over") from None

    def __exit__(self, *exc: object) -> None:
        if self.fd is not None:
            os.close(self.fd)
            self.path.unlink(missing_ok=True)


def _alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@dataclass
class RunSummary:
    out: Path
    cases: int
    written: int
    skipped: int
    failed: list                      # (index, error)
    wall_s: float
    simulated_s: float
    engine: str
    startup_s: float                  # the engine's start-up and warm-up
    removed: int = 0                  # stale temporary files and superseded case files
    run_s: float = 0.0                # the cases' part of wall_s (no start-up)

    @property
    def ok(self) -> bool:
        return not self.failed


class _Bar:
    """Cases done, simulated seconds per wall second and the ETA on stderr (tqdm if
    installed, else a plain line at most once a second)."""

    def __init__(self, total: int, stream: Any = None) -> None:
        self.total, self.done, self.sim_s = total, 0, 0.0
        self.t0 = time.perf_counter()
        self.stream = stream or sys.stderr
        self._last = 0.0
        try:
            from tqdm import tqdm
            self.bar = tqdm(total=total, unit="case", file=self.stream, mininterval=0.5,
                            dynamic_ncols=True, desc="cases")
        except ImportError:
            self.bar = None

    def update(self, sim_s: float) -> None:
        self.done += 1
        self.sim_s += sim_s
        rate = self.sim_s / max(time.perf_counter() - self.t0, 1e-9)
        if self.bar is not None:
            self.bar.set_postfix_str(f"{rate:.1f} simulated s per s", refresh=False)
            self.bar.update(1)
            return
        now = time.perf_counter()
        if now - self._last >= 1.0 or self.done == self.total:
            self._last = now
            el = now - self.t0
            eta = el / self.done * (self.total - self.done)
            print(f"cases {self.done}/{self.total}, {rate:.1f} simulated s per s, "
                  f"{el:.0f} s elapsed, ETA {eta:.0f} s", file=self.stream, flush=True)

    def write(self, text: str) -> None:
        if self.bar is not None:
            self.bar.write(text, file=self.stream)
        else:
            print(text, file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run_plan(plan: Plan, *, workers: int | None = None, scheduler: str | None = None,
             progress: bool = True, order: Sequence[int] | None = None,
             say: Callable[[str], object] | None = None,
             engine: Engine | None = None) -> RunSummary:
    """Run the cases the plan has left, journal each, write the manifest.

    ``order``: the submission order (case indices; default the spec's), for tests:
    the data do not depend on it. ``say``: a function for the lines of text (default
    stderr). ``engine``: a started :class:`~.engine.Engine` to use (and leave
    running) instead of starting one from ``workers`` / ``scheduler``."""
    say = say or (lambda m: print(m, file=sys.stderr, flush=True))
    out, rows = plan.out, plan.spec.rows
    todo = list(plan.todo)
    if order is not None:
        pending = set(plan.todo)
        todo = [i for i in order if i in pending]
        if sorted(todo) != sorted(plan.todo):
            raise ValueError("order must hold every case to run once")
    t0 = time.perf_counter()
    own = engine is None and bool(todo)
    if own:
        engine = Engine(workers, scheduler, warm=warm_up)
    # the folder's lock first (a second run on it is refused before a cluster starts),
    # then the engine (one that cannot start leaves the folder as it was)
    _Lock(out).refuse_if_held()
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    with _Lock(out):
        try:
            started = engine if own and engine is not None else contextlib.nullcontext(engine)
            with started:
                if engine is not None and todo:
                    say(f"running on {engine.describe()} (start-up {engine.startup_s:.1f} s, "
                        f"warm-up {engine.warm_s:.1f} s)")
                t_run = time.perf_counter()
                results, failed, written, removed = _run_locked(plan, todo, engine,
                                                                progress, say)
                t_run = time.perf_counter() - t_run
        except EngineError:
            if created:
                shutil.rmtree(out, ignore_errors=True)
            raise
    sim = sum(rows[i]["duration_s"] for i in results if i not in plan.complete)
    return RunSummary(out, len(rows), written, len(plan.complete), failed,
                      time.perf_counter() - t0, sim, engine.describe() if engine else "-",
                      engine.startup_s + engine.warm_s if engine else 0.0, removed, t_run)


def _run_locked(plan: Plan, todo: list, engine: Engine | None, progress: bool,
                say: Callable[[str], object]) -> tuple[dict, list, int, int]:
    out, rows = plan.out, plan.spec.rows
    results = dict(plan.complete)
    failed, written, removed = [], 0, 0
    for p in plan.stale_parts + plan.superseded:
        try:
            p.unlink()
            removed += 1
        except FileNotFoundError:
            pass
    if plan.spec.text:
        (out / (SPEC_COPY + ".part")).write_text(plan.spec.text, encoding="utf-8")
        os.replace(out / (SPEC_COPY + ".part"), out / SPEC_COPY)
    bar = _Bar(len(todo)) if progress and todo else None
    try:
        if todo and engine is not None:
            with open(out / JOURNAL, "a", encoding="utf-8") as journal:
                for o in engine.map(run_case, [rows[i] for i in todo],
                                    keys=[case_id(rows[i]) for i in todo],
                                    args=(str(out.absolute()),)):
                    i = todo[o.index]
                    if o.ok:
                        results[i] = o.result
                        written += 1
                        journal.write(json.dumps(o.result, sort_keys=True) + "\n")
                        journal.flush()
                    else:
                        failed.append((i, o.error))
                        line = (f"case {i} ({case_id(rows[i])}) failed: {o.error}; row: "
                                f"{_describe(rows[i]['condition'], rows[i]['seed'])}, "
                                f"scenario {rows[i]['scenario']} {rows[i]['changes']}")
                        (bar.write if bar else say)(line)
                    if bar:
                        bar.update(rows[i]["duration_s"])
    finally:
        # after a Ctrl-C too (a second one, or the group's copy of it, must not cut the
        # manifest short)
        with sigint_ignored(sigterm=True):
            if bar:
                bar.close()
            write_manifest(out, rows, results, dict(failed))
            if len(results) == len(rows):
                (out / JOURNAL).unlink(missing_ok=True)
    return results, failed, written, removed


def severity_steps(row: dict) -> list[tuple[int, float]]:
    """``(sample index, severity)`` of each change of a case that changes its fault's
    severity (a scheduled value equal to the one in force is no change)."""
    current = float(row["initial"].get("severity", row["condition"]["severity"]))
    steps = []
    for k, ch in row["changes"]:
        if "severity" in ch and float(ch["severity"]) != current:
            current = float(ch["severity"])
            steps.append((int(k), current))
    return steps


def manifest_rows(rows: list, results: dict, failed: dict) -> list:
    """The manifest's rows (dicts, one per case, in spec order)."""
    out = []
    for i, row in enumerate(rows):
        h = row_hash(row)
        names = file_names(row)
        res = results.get(i)
        status = "ok" if res else ("failed" if i in failed else "missing")
        fs = row["sample_rate_hz"]
        r = {"case": i, "case_id": case_id(h), "status": status, "error": failed.get(i, ""),
             "file": names["mcap"], "sha256": res["files"]["mcap"]["sha256"] if res else "",
             "bytes": res["files"]["mcap"]["bytes"] if res else 0}
        for f in row["formats"]:
            if f != "mcap":
                r[f"{f}_file"] = names[f]
                r[f"{f}_sha256"] = res["files"][f]["sha256"] if res else ""
        r.update(row["condition"])
        r["coulomb_mu_used"] = res["coulomb_mu_used"] if res else float("nan")
        r["contact_loss_samples"] = int(res.get("contact_loss_samples", -1)) if res else -1
        r["seed"] = row["seed"]
        r["scenario"] = row["scenario"]
        # the fault's onset: the first sample where the severity changes (a speed
        # profile's ramp is a change too, but not a fault; a growth from 0 sets 0 first)
        steps = severity_steps(row)
        onsets = [k for k, _sev in steps]
        r["onset_sample"] = onsets[0] if onsets else -1
        r["onset_s"] = onsets[0] / fs if onsets else float("nan")
        r["onset_samples"] = onsets
        r["onset_severities"] = [sev for _k, sev in steps]
        r["channels"] = list(row["channels"])
        r.update({"duration_s": row["duration_s"], "samples": row["samples"],
                  "sample_rate_hz": fs, "settle_s": row["settle_s"],
                  "block_size": row["block_size"], "row_hash": h,
                  "gear_sim_ros": row["gear_sim_ros"], "format_version": FORMAT_VERSION,
                  "result": json.dumps(res, sort_keys=True) if res else ""})
        out.append(r)
    return out


def write_manifest(out: Path, rows: list, results: dict, failed: dict) -> None:
    """``manifest.parquet`` and ``manifest.csv`` (each as .part, then renamed)."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    table_rows = manifest_rows(rows, results, failed)
    if not table_rows:
        return
    table = pa.Table.from_pylist(table_rows)
    table = table.replace_schema_metadata({"gear_sim_ros.dataset_format": str(DATASET_FORMAT),
                                           "gear_sim_ros": __version__})
    part = out / (MANIFEST + ".part")
    pq.write_table(table, part)
    os.replace(part, out / MANIFEST)
    part = out / (MANIFEST_CSV + ".part")
    with open(part, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        cols = [c for c in table_rows[0] if c != "result"]
        w.writerow(cols)
        for r in table_rows:
            w.writerow([";".join(str(x) for x in r[c]) if isinstance(r[c], list) else
                        (repr(r[c]) if isinstance(r[c], float) else r[c]) for c in cols])
    os.replace(part, out / MANIFEST_CSV)


def run_dataset(spec: DatasetSpec | str | os.PathLike, out: str | os.PathLike, *,
                workers: int | None = None, scheduler: str | None = None,
                progress: bool = False, order: Sequence[int] | None = None,
                say: Callable[[str], object] | None = None) -> RunSummary:
    """:func:`plan_dataset` then :func:`run_plan` (the library's one call)."""
    return run_plan(plan_dataset(spec, out), workers=workers, scheduler=scheduler,
                    progress=progress, order=order, say=say or (lambda m: None))


# --- reading a dataset back ------------------------------------------------------------------
class Dataset:
    """A dataset folder: ``manifest`` (a pyarrow Table, one row per case), ``len()``,
    ``rows()`` (dicts), ``ds[i]`` / ``columns(i)`` (a dict of numpy arrays)."""

    def __init__(self, root: Path, manifest: Any) -> None:
        self.root = root
        self.manifest = manifest
        self._rows = manifest.to_pylist()

    def __len__(self) -> int:
        return len(self._rows)

    def rows(self) -> list:
        return [dict(r) for r in self._rows]

    def row(self, i: int) -> dict:
        return dict(self._rows[i])

    def __getitem__(self, i: int) -> dict:
        return self.columns(i)

    def __iter__(self) -> Iterator[tuple[dict, dict]]:
        for i in range(len(self)):
            yield self.row(i), self.columns(i)

    def columns(self, i: int, channels: Sequence[str] | None = None,
                source: str | None = None) -> dict:
        """The case's columns (float32, one value per sample from sample 0). ``channels``
        default the spec's; ``source``: ``npz``, ``parquet`` or ``mcap`` (default the
        first the case has, in that order)."""
        r = self._rows[i]
        if r["status"] != "ok":
            raise DatasetError(f"{self.root}: case {i} is {r['status']}"
                               + (f" ({r['error']})" if r["error"] else ""))
        want = list(channels) if channels is not None else list(r["channels"])
        bad = [c for c in want if c not in CHANNELS]
        if bad:
            raise DatasetError(f"channels: {bad[0]!r} is not a column; columns: "
                               + ", ".join(CHANNELS))
        stored = [f for f in ("npz", "parquet") if r.get(f"{f}_file")]
        if source is None:
            fits = set(want) <= set(r["channels"])
            source = next((f for f in stored if fits), "mcap")
        elif source not in FORMATS:
            raise DatasetError(f"source = {source!r} is not allowed: one of "
                               + ", ".join(FORMATS))
        elif source != "mcap" and (source not in stored or not set(want) <= set(r["channels"])):
            raise DatasetError(f"{self.root}: case {i} has no {source} file with "
                               + ", ".join(want))
        if source == "npz":
            with np.load(self.root / r["npz_file"]) as z:
                return {c: z[c] for c in want}
        if source == "parquet":
            import pyarrow.parquet as pq
            t = pq.read_table(self.root / r["parquet_file"], columns=want)
            return {c: t.column(c).to_numpy() for c in want}
        return read_case_columns(self.root / r["file"], want)

    def spec_row(self, i: int) -> dict:
        """The full spec row of case ``i``, as its MCAP file stores it (metadata record
        ``gear_sim_ros.dataset``): everything its data depend on."""
        from mcap.reader import make_reader
        path = self.root / self._rows[i]["file"]
        with open(path, "rb") as f:
            for m in make_reader(f).iter_metadata():
                if m.name == "gear_sim_ros.dataset":
                    return json.loads(m.metadata["row"])
        raise DatasetError(f"{path}: no dataset row in it")

    def verify(self) -> list:
        """Indices of the complete cases whose files do not match their sha256."""
        bad = []
        for i, r in enumerate(self._rows):
            if r["status"] != "ok":
                continue
            res = json.loads(r["result"])
            if any(sha256_file(self.root / v["file"]) != v["sha256"]
                   for v in res["files"].values()):
                bad.append(i)
        return bad


def read_case_columns(path: str | os.PathLike, channels: Sequence[str] = CHANNELS) -> dict:
    """Columns of a case (or of any recording of the simulator's topics) from its MCAP."""
    from ..recording.reader import iter_messages, topics
    from ..table import read_table
    channels = list(channels)
    available = topics(path)
    wanted = []
    for t in (TOPIC_VIBRATION, TOPIC_TRUTH):
        cols = VIBRATION_COLUMNS if t == TOPIC_VIBRATION else TRUTH_COLUMNS
        if any(c in cols for c in channels) and t in available:
            wanted.append(t)
    parts: dict[str, list] = {c: [] for c in channels}
    for topic, *_x, msg in iter_messages(path, wanted):
        arr = read_table(msg)
        for c in channels:
            if c in (arr.dtype.names or ()):
                parts[c].append(np.array(arr[c]))
    missing = [c for c, v in parts.items() if not v]
    if missing:
        raise DatasetError(f"{path}: no column {missing[0]!r} in the recording")
    return {c: np.concatenate(v) for c, v in parts.items()}


def load(root: str | os.PathLike) -> Dataset:
    """A dataset folder written by ``gear-sim dataset``: the manifest as a pyarrow
    Table (``.manifest``; ``.manifest.to_pandas()`` with pandas installed) and each
    case's columns as numpy arrays (``ds[i]["pinion_y"]``)."""
    root = Path(root)
    m = root / MANIFEST
    if not m.is_file():
        raise DatasetError(f"{root}: no {MANIFEST} (not a dataset folder, or its first run "
                           "was killed before it wrote one: run it again to resume)")
    try:
        import pyarrow.parquet as pq
    except ImportError:
        raise DatasetError("reading a dataset needs pyarrow: pip install "
                           "'gear_sim_ros[dataset]'") from None
    try:
        table = pq.read_table(m)
    except Exception as e:          # pyarrow's ArrowInvalid, OSError...: not a Parquet file
        text = (str(e).strip().splitlines() or [type(e).__name__])[0]
        raise DatasetError(f"{m}: cannot read it as a Parquet manifest ({text}); run "
                           "gear-sim dataset again on its spec to rewrite it") from None
    meta = table.schema.metadata or {}
    fmt = meta.get(b"gear_sim_ros.dataset_format")
    missing = [c for c in ("case", "case_id", "status", "file") if c not in table.column_names]
    if fmt is None or not fmt.isdigit() or missing:
        raise DatasetError(f"{m}: not a gear-sim dataset manifest ("
                           + (f"no column {missing[0]!r}" if missing else
                              "no gear_sim_ros.dataset_format in its metadata") + ")")
    if int(fmt) > DATASET_FORMAT:
        raise DatasetError(f"{m}: dataset format {int(fmt)}; this gear_sim_ros reads "
                           f"format {DATASET_FORMAT}: upgrade it")
    return Dataset(root, table)
