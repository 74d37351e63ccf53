"""Reading the parameters file (``config/gear_sim.yaml``) without ROS.

The file is in the ROS 2 parameters format (``node: {ros__parameters: {...}}``)
so the same file configures the node and the plain-Python tools. This module
turns it into :class:`~gear_sim_ros.physics.model.ModelParams` and
:class:`~gear_sim_ros.physics.model.Condition`, converting the engineering
units of the file (rpm, mm, mPa s...) to SI once.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Collection, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from ..errors import GearSimError
from ..parameters import CONDITION_KEYS, group_keys, model_fields
from ..physics.geometry import GearGeometry
from ..physics.model import Condition, ModelParams
from ..physics.sensors import SensorChainParams
from .errors import ConfigError
from .sensors import check_keys, sensor_chain

PACKAGE = "gear_sim_ros"
DEFAULT_FILE = "gear_sim.yaml"
NODE = "gear_simulator"

# the keys of each section, from the one parameter table
GEOMETRY_KEYS = group_keys("geometry")
MODEL_KEYS = group_keys("model")
SAMPLING_KEYS = group_keys("sampling")
GEARS_KEYS = group_keys("gears")


@dataclass
class SimConfig:
    """A parsed parameters file."""

    params: ModelParams
    condition: Condition
    seed: int = 0
    path: Path | str | None = None    # the file, or what the values came from (a node)
    extra: dict = field(default_factory=dict)   # top-level keys for other tools (nodes)
    #: the sensor chain when ``sensors.enabled`` (None: off, or no ``sensors`` section)
    sensors: SensorChainParams | None = None


def config_dir() -> Path:
    """The folder of the shipped parameter files.

    Found in a source checkout (``<repo>/config``), in the install the module itself
    came from (``<prefix>/share/gear_sim_ros/config`` above its ``lib/``: a pip install's
    or a colcon overlay's), then under ``sys.prefix`` and the ament index. The module's
    own install comes first so that a colcon overlay built over a venv that also holds a
    pip install reads its own files, not the venv's.
    """
    candidates = config_candidates(Path(__file__).resolve().parent.parent, Path(sys.prefix),
                                   os.environ.get("AMENT_PREFIX_PATH", ""))
    for c in candidates:
        if (c / DEFAULT_FILE).is_file():
            return c
    raise ConfigError("cannot find the shipped config folder; looked in "
                      + ", ".join(str(c) for c in candidates))


def config_candidates(package_dir: Path, prefix: Path, ament_prefix_path: str) -> list[Path]:
    """Where ``config_dir`` looks, in order, for the package found at ``package_dir``."""
    share = Path("share") / PACKAGE / "config"
    out = [package_dir.parent / "config"]
    # <prefix>/lib/pythonX.Y/site-packages/gear_sim_ros: the prefix above the nearest lib/
    out += [p.parent / share for p in package_dir.parents if p.name in ("lib", "lib64")][:1]
    out.append(prefix / share)
    out += [Path(a) / share for a in ament_prefix_path.split(os.pathsep) if a]
    return list(dict.fromkeys(out))


def default_config_path() -> Path:
    return config_dir() / DEFAULT_FILE


def read_text(path: str | os.PathLike, kind: str) -> str:
    """A text file's content; ConfigError (one line) if it is missing, unreadable or
    not UTF-8. ``kind`` names the file in the message ("parameters")."""
    path = Path(path)
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such {kind} file") from None
    except UnicodeDecodeError as e:
        raise ConfigError(f"{path}: not a text file (byte {e.start} is not UTF-8); a YAML "
                          f"{kind} file is needed") from None
    except OSError as e:
        raise ConfigError(f"{path}: cannot read it ({e.strerror or type(e).__name__})") \
            from None


def parse_yaml(text: str, path: str | os.PathLike) -> object:
    """YAML text as Python data; ConfigError (one line, naming ``path``) if it is not."""
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as e:
        first = (str(e).splitlines() or [""])[0]
        raise ConfigError(f"{path}: cannot read it as YAML ({type(e).__name__}: {first})") \
            from None


def read_yaml(path: str | os.PathLike, kind: str) -> object:
    """A YAML file's content; ConfigError (one line) if it is missing, unreadable, not
    UTF-8 text or not YAML. ``kind`` names the file in the message ("parameters")."""
    return parse_yaml(read_text(path, kind), path)


def read_parameters(path: str | os.PathLike | None = None, node: str = NODE) -> tuple[dict, Path]:
    """The ``ros__parameters`` mapping of ``node`` in a parameters file."""
    path = Path(path) if path is not None else default_config_path()
    doc = read_yaml(path, "parameters")
    if not isinstance(doc, dict):
        raise ConfigError(f"{path}: expected 'node_name: {{ros__parameters: ...}}' at the top")
    entry = doc.get(node, doc.get("/**"))
    if entry is None and len(doc) == 1:
        entry = next(iter(doc.values()))
    if not isinstance(entry, dict) or not isinstance(entry.get("ros__parameters"), dict):
        raise ConfigError(f"{path}: no '{node}: ros__parameters:' section")
    return entry["ros__parameters"], path


def _group(values: dict, name: str, keys: Sequence[str], path: Path | str | None) -> dict:
    g = values.get(name, {})
    if not isinstance(g, dict):
        raise ConfigError(f"{path}: '{name}' must be a mapping")
    unknown = sorted(set(g) - set(keys))
    if unknown:
        raise ConfigError(f"{path}: unknown parameter {name}.{unknown[0]}; known: "
                          + ", ".join(keys))
    return g


def parse_parameters(values: dict, path: Path | str | None = None,
                     extra_keys: Collection[str] = ()) -> SimConfig:
    """Build a :class:`SimConfig` from a ``ros__parameters`` mapping."""
    known = set(CONDITION_KEYS) | {"seed", "geometry", "model", "sampling", "gears",
                                   "sensors"} \
        | set(extra_keys)
    unknown = sorted(set(values) - known)
    if unknown:
        raise ConfigError(f"{path}: unknown parameter {unknown[0]!r}")
    section = check_keys(values["sensors"], path) if "sensors" in values else None
    try:
        geo = _group(values, "geometry", GEOMETRY_KEYS, path)
        geometry = GearGeometry.from_table(**geo)
        # inertia_pinion / inertia_gear absent: None, a solid disc (ModelParams.ip, .ig)
        mod = model_fields(_group(values, "model", MODEL_KEYS, path))
        smp = _group(values, "sampling", SAMPLING_KEYS, path)
        gears = _group(values, "gears", GEARS_KEYS, path)
        params = ModelParams(geometry=geometry, **mod,
                             sample_rate=smp["sample_rate_hz"], substeps=smp["substeps"],
                             table_per_mesh=smp["table_per_mesh"], **gears)
        cond = Condition.from_engineering(**{k: values[k] for k in CONDITION_KEYS if k in values})
        cond.check_for(geometry)
        sensors = None
        if section is not None:
            enabled, chain = sensor_chain(section, params.sample_rate * params.substeps)
            sensors = chain if enabled else None
    except GearSimError as e:
        raise ConfigError(f"{path}: {e}" if path else str(e)) from None
    except (TypeError, KeyError) as e:
        raise ConfigError(f"{path}: missing or malformed parameter ({e})") from None
    extra = {k: values[k] for k in extra_keys if k in values}
    return SimConfig(params, cond, int(values.get("seed", 0)), path, extra, sensors)


def merge(base: dict, override: dict) -> dict:
    """``override`` on top of ``base``, group by group."""
    out = dict(base)
    for k, v in override.items():
        out[k] = merge(base[k], v) if isinstance(v, dict) and isinstance(base.get(k), dict) else v
    return out


def load_config(path: str | os.PathLike[str] | None = None, node: str = NODE,
                extra_keys: Collection[str] = ()) -> SimConfig:
    """Read and validate a parameters file.

    The shipped file gives every value; a user's file (``path``) needs only the
    values it changes.
    """
    values, default_path = read_parameters(None, node)
    if path is not None:
        user, path = read_parameters(path, node)
        values = merge(values, user)
    return parse_parameters(values, path or default_path, extra_keys)
