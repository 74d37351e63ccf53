"""Bad input, generated: from the parameter table and from every command's arguments.

Nothing here is a hand-written list of cases. The node parameters come from the
spec tables of :mod:`gear_sim_ros.parameters` (each gets a value of the wrong
type, one out of its range, NaN or infinity, an empty string, in turn); the
plain commands' options and positionals come from their argparse definitions
(:data:`gear_sim_ros.cli.COMMANDS` and the replay's parser), each given what
its type or its role (a file, a folder, an output) cannot take: NaN, infinity,
a huge or negative number, text for a number, a value for a flag, a missing,
empty, binary, truncated or directory file, a path through a file, a path with
spaces, an unwritable output.

Each case runs as a user runs it (a subprocess in an empty folder) and must
give exit 2, one line on stderr starting ``PROG: error:``, no traceback, and
leave the folder as it was.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

import pytest

from gear_sim_ros import cli
from gear_sim_ros.parameters import (
    DETECTOR,
    DIAGNOSTICS,
    GEARS,
    RECORDER,
    SENSORS,
    STREAM,
    ParamSpec,
    condition_specs,
)
from gear_sim_ros.ros.help import replay_parser

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.system

# --- node parameters, from the tables ------------------------------------------------------
NODE_TABLES = {"simulator": tuple(condition_specs(58)) + STREAM + GEARS + SENSORS,
               "diagnostics": DIAGNOSTICS,
               "recorder": RECORDER, "detector": DETECTOR}
#: parameters that name files, tried with the file kinds below instead
FILE_PARAMETERS = {"scenario_file", "output"}


def _bad_values(spec: ParamSpec) -> list[tuple[str, str]]:
    """(kind, ``-p`` YAML value) that ``spec`` cannot take."""
    out: list[tuple[str, str]] = []
    if spec.choices:
        out.append(("not a choice", "no_such_choice"))
        # a number is a choice's name for the accuracy grades (5 is one): one beyond them
        out.append(("a number for a choice", "5") if "5" not in spec.choices else
                   ("a number beyond the choices", "13"))
    elif spec.type is bool:
        out += [("text for a boolean", "maybe"), ("a number for a boolean", "2")]
    elif spec.type in (int, float):
        if spec.low is not None:
            out.append(("below the range", repr(spec.low - max(1.0, abs(spec.low)))))
        if spec.high is not None:
            out.append(("above the range", repr(spec.high * 2 + 1)))
        out.append(("text for a number", "abc"))
        if spec.type is float:
            out += [("NaN", ".nan"), ("infinity", ".inf")]
        else:
            out.append(("a fraction for an integer", "1.5"))
    elif spec.type is list:
        out += [("text for a list", "abc"), ("a mixed list", "[1.0, abc]")]
    elif spec.type is str and spec.name not in FILE_PARAMETERS:
        out.append(("a number for a string", "[1, 2]"))
    return out


def _turns(values: tuple, k: int, counter: list[int]) -> list:
    """``k`` of ``values``, starting where the last call stopped: every value is met
    across the arguments without each argument taking all of them."""
    out = [values[(counter[0] + j) % len(values)] for j in range(min(k, len(values)))]
    counter[0] += k
    return out


def node_parameter_cases() -> list[tuple[str, object, str]]:
    """(id, argv, prog): every spec of every node table, its bad kinds taken in turn so
    each spec gets one and every kind appears for many specs."""
    cases: list[tuple[str, object, str]] = []
    turn = [0]
    for node, specs in NODE_TABLES.items():
        for spec in specs:
            bad = _bad_values(spec)
            if not bad:
                continue
            for kind, value in _turns(tuple(bad), 1, turn):
                cases.append((f"{node}-{spec.name}-{kind.replace(' ', '_')}",
                              [node, "--ros-args", "-p", f"{spec.name}:={value}"], node))
    return cases


# --- files: the kinds a file argument must refuse --------------------------------------------
FILE_KINDS = ("missing", "directory", "binary", "empty", "truncated", "through-a-file",
              "spaces-missing")
OUT_KINDS = ("an-existing-file", "under-a-file", "unwritable")


def make_file(kind: str, tmp: Path, valid: Path | None) -> str:
    """A path of ``kind`` inside ``tmp`` (made now), relative to it."""
    if kind == "missing":
        return "no_such_file.yaml"
    if kind == "directory":
        (tmp / "adir").mkdir(exist_ok=True)
        return "adir"
    if kind == "binary":
        (tmp / "binary.bin").write_bytes(bytes(range(256)) * 4)
        return "binary.bin"
    if kind == "empty":
        (tmp / "empty.yaml").write_bytes(b"")
        return "empty.yaml"
    if kind == "truncated":
        # a recording cut in half; a text file cut just inside a bracket past its middle,
        # so that what is left is not a shorter valid file
        data = valid.read_bytes() if valid is not None else b"a: [1, 2]"
        cut = len(data) // 2
        if valid is not None and valid.suffix == ".yaml":
            opens = [i for i, b in enumerate(data) if b in b"[{"]
            cut = next((i for i in opens if i >= cut), opens[-1]) + 1
        name = "half" + (valid.suffix if valid else ".yaml")
        (tmp / name).write_bytes(data[:cut])
        return name
    if kind == "through-a-file":
        (tmp / "afile").write_text("keep me")
        return "afile/inside.yaml"
    if kind == "spaces-missing":
        (tmp / "a dir with spaces").mkdir(exist_ok=True)
        return "a dir with spaces/no such file.yaml"
    raise AssertionError(kind)


def make_out(kind: str, tmp: Path) -> str:
    if kind == "an-existing-file":
        (tmp / "afile").write_text("keep me")
        return "afile"
    if kind == "under-a-file":
        (tmp / "afile").write_text("keep me")
        return "afile/sub"
    return "/proc/gear_sim_no_such/out"


# --- the plain commands' arguments, from their parsers ---------------------------------------
def parsers() -> dict[str, argparse.ArgumentParser]:
    out = {}
    for name, (help_, build, _run) in cli.COMMANDS.items():
        p = cli.OneLineParser(prog=f"gear-sim {name}", description=help_)
        build(p)
        out[name] = p
    out["replay"] = replay_parser()
    return out


#: what each command needs to reach its checks (placeholders filled in per case)
BASE = {"analyze": ["{rec}", "--out", "o"], "recover": ["{rec}", "new.mcap"],
        "info": ["{rec}"], "dataset": ["{spec}", "--out", "ds", "--dry-run"],
        "score": ["{dataset}", "--out", "o", "--workers", "0"],
        "study": ["--out", "o"], "bench": ["diagnostics"], "replay": ["{rec}"]}
#: the role of each positional and file option (what kind of path it takes), and for a
#: positional its place-holder in BASE
ROLES = {("analyze", "file"): "recording", ("recover", "file"): "recording",
         ("info", "file"): "recording", ("replay", "file"): "recording",
         ("dataset", "spec"): "yaml", ("score", "dataset"): "dataset-folder",
         ("study", "--config"): "yaml", ("bench", "--config"): "yaml",
         ("recover", "output"): "output-file"}
TOKENS = {"file": "{rec}", "spec": "{spec}", "dataset": "{dataset}", "output": "new.mcap"}
NUMBER_VALUES = {float: ("nan", "inf", "-1e9", "1e12", "abc"), int: ("-5", "abc", "1.5",
                                                                     "99999999")}


def _set(argv: list[str], opt: str, value: str) -> list[str]:
    """``argv`` with option (or positional) ``opt`` set to ``value``."""
    argv = list(argv)
    if not opt.startswith("-"):
        argv[argv.index(TOKENS[opt])] = value
    elif opt in argv:
        argv[argv.index(opt) + 1] = value
    else:
        argv += [opt, value]
    return argv


def command_cases() -> list[tuple[str, object, str]]:
    """(id, argv or a file case, prog) for every argument of every plain command."""
    cases: list[tuple[str, object, str]] = []
    turn_files, turn_numbers = [0], [0]
    for name, p in parsers().items():
        base, prog = BASE[name], f"gear-sim {name}"

        def add(what: str, argv: object, name: str = name, prog: str = prog) -> None:
            cases.append((f"{name}-{what}", argv, prog))
        for action in p._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            opt = action.option_strings[-1] if action.option_strings else action.dest
            role = ROLES.get((name, opt))
            if role in ("recording", "yaml", "dataset-folder"):
                for kind in _turns(FILE_KINDS, 4, turn_files):
                    add(f"{opt}-{kind}", ("FILE", kind, role, name, opt))
            elif role == "output-file" or opt == "--out":
                for kind in OUT_KINDS:
                    add(f"{opt}-{kind}", ("OUT", kind, name, opt))
            elif isinstance(action, (argparse._StoreTrueAction, argparse._StoreFalseAction)):
                add(f"{opt}-a-value-for-a-flag", base + [f"{opt}=yes"])
            elif action.choices:
                add(f"{opt}-not-a-choice", _set(base, opt, "bogus") if action.option_strings
                    else ["bogus"])
            elif action.type in NUMBER_VALUES:
                for v in _turns(NUMBER_VALUES[action.type], 2, turn_numbers):
                    add(f"{opt}-{v}", _set(base, opt, v))
            elif opt == "--channel":
                add(f"{opt}-no-such-channel", _set(base, opt, "foo"))
            elif opt == "--scheduler":
                for v in ("not-an-address", "tcp://127.0.0.1:1"):
                    add(f"{opt}-{v.split(':')[0]}", base + [opt, v])
            elif opt == "--detector":
                for v in ("no_such_module:f", "justaname"):
                    add(f"{opt}-{v}", base + [opt, v])
            elif opt == "--topics":
                add(f"{opt}-not-in-the-recording", base + [opt, "/no/such/topic"])
            elif opt == "--live":
                add(f"{opt}-with---detector", base + [opt, "true", "--detector", "rms"])
        # a required positional left out: argparse's own error, one line
        if any(not a.option_strings and a.nargs is None and not a.choices for a in p._actions):
            add("nothing-given", [])
    return cases


NODE_FILE_CASES = (
    [(f"simulator-scenario_file-{k}", ("NODEFILE", k, "scenario_file"), "simulator")
     for k in FILE_KINDS] +
    [(f"pipeline-scenario_file-{k}", ("PIPEFILE", k, "scenario_file"), "pipeline")
     for k in ("binary", "truncated", "directory")] +
    [(f"simulator-params-file-{k}", ("PARAMS", k), "simulator")
     for k in ("missing", "binary", "directory", "truncated")] +
    [(f"recorder-output-{k}", ("RECOUT", k), "recorder")
     for k in ("directory", "under-a-file", "unwritable")])

CASES = node_parameter_cases() + command_cases() + NODE_FILE_CASES
IDS = [c[0] for c in CASES]
assert len(set(IDS)) == len(IDS), [i for i in IDS if IDS.count(i) > 1]


def test_there_are_enough_generated_cases():
    assert len(CASES) >= 60, len(CASES)
    # every node parameter with a range, and every command, is met
    assert {c[2] for c in CASES} >= {"simulator", "diagnostics", "recorder", "detector",
                                     "pipeline"} | {f"gear-sim {n}" for n in BASE}


# --- fixtures: a valid recording, spec and dataset to start from ---------------------------
@pytest.fixture(scope="module")
def valid(tmp_path_factory):
    from test_cli_errors import write_recording

    from gear_sim_ros import dataset as D
    d = tmp_path_factory.mktemp("valid")
    rec = d / "run.mcap"
    write_recording(rec, 2.0)
    spec = d / "spec.yaml"
    spec.write_text("seed: 1\nduration_s: 1.0\nsettle_s: 0.1\ngrid: {severity: [0.0, 1.0]}\n"
                    "random: {cases: 3}\nscenario: {kind: onset, onset_s: [0.3, 0.6]}\n")
    ds = d / "ds"
    assert D.run_dataset(spec, ds, workers=0).ok
    scenario = d / "scenario.yaml"
    scenario.write_text("scenario:\n  - {time: 0.0, severity: 0.0}\n  - {time: 0.5, "
                        "severity: 0.5}\n")
    return {"rec": rec, "spec": spec, "dataset": ds, "scenario": scenario,
            "params": ROOT / "config" / "gear_sim.yaml"}


def _dataset_kind(kind: str, tmp: Path, valid: dict) -> str:
    """A folder argument of ``kind``: the file kinds plus a folder without a manifest
    and one whose manifest is garbage."""
    if kind == "directory":         # a folder, but not a dataset's
        (tmp / "adir").mkdir(exist_ok=True)
        return "adir"
    if kind in ("binary", "truncated", "empty"):
        d = tmp / f"ds_{kind}"
        d.mkdir()
        src = valid["dataset"] / "manifest.parquet"
        data = {"binary": bytes(range(256)) * 4, "empty": b"",
                "truncated": src.read_bytes()[:src.stat().st_size // 2]}[kind]
        (d / "manifest.parquet").write_bytes(data)
        return d.name
    return make_file(kind, tmp, None)


def resolve(case, tmp: Path, valid: dict) -> list[str]:
    """The argv of a case, with its files made inside ``tmp``."""
    _cid, spec, prog = case
    fill = {"rec": str(valid["rec"]), "spec": str(valid["spec"]),
            "dataset": str(valid["dataset"])}
    if isinstance(spec, list):         # a node's argv is whole; a command's follows its name
        head = [prog.split()[-1]] if prog.startswith("gear-sim ") else []
        return head + [a.format(**fill) for a in spec]
    what = spec[0]
    if what == "FILE":
        _w, kind, role, name, opt = spec
        if role == "dataset-folder":
            path = _dataset_kind(kind, tmp, valid)
        else:
            path = make_file(kind, tmp, valid["rec"] if role == "recording" else valid["spec"])
        return [name] + [a.format(**fill) for a in _set(BASE[name], opt, path)]
    if what == "OUT":
        _w, kind, name, opt = spec
        return [name] + [a.format(**fill) for a in _set(BASE[name], opt, make_out(kind, tmp))]
    if what in ("NODEFILE", "PIPEFILE"):
        _w, kind, param = spec
        path = make_file(kind, tmp, valid["scenario"])
        node = "simulator" if what == "NODEFILE" else "pipeline"
        extra = ["-p", "output:=o.mcap"] if node == "pipeline" else []
        return [node, "--ros-args", "-p", f"{param}:={path}", *extra]
    if what == "PARAMS":
        path = make_file(spec[1], tmp, valid["params"])
        return ["simulator", "--ros-args", "--params-file", path]
    if what == "RECOUT":
        kind = spec[1]
        path = {"directory": make_file("directory", tmp, None),
                "under-a-file": make_out("under-a-file", tmp) + ".mcap",
                "unwritable": make_out("unwritable", tmp) + ".mcap"}[kind]
        return ["recorder", "--ros-args", "-p", f"output:={path}"]
    raise AssertionError(spec)


def tree(folder: Path) -> dict:
    return {p.relative_to(folder): None if p.is_dir() else p.read_bytes()
            for p in sorted(folder.rglob("*"))}


def run_case(case, valid: dict, folder: Path) -> dict:
    """Run one case in its own empty folder; what a test needs to judge it."""
    folder.mkdir()
    argv = resolve(case, folder, valid)
    before = tree(folder)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    try:
        r = subprocess.run([sys.executable, "-m", "gear_sim_ros.cli", *argv], cwd=folder,
                           env=env, capture_output=True, text=True, timeout=120,
                           stdin=subprocess.DEVNULL)
        code, err = r.returncode, r.stderr
    except subprocess.TimeoutExpired as e:     # it ran instead of refusing: a failure
        code = "still running after 120 s"
        err = (e.stderr or b"").decode(errors="replace") if isinstance(e.stderr, bytes) \
            else (e.stderr or "")
    after = tree(folder)
    return {"argv": argv, "code": code, "stderr": err,
            "changed": sorted(str(p) for p in set(before) ^ set(after)
                              if before.get(p) != after.get(p)) or
            sorted(str(p) for p in before if before[p] != after.get(p))}


@pytest.fixture(scope="module")
def outcomes(valid, tmp_path_factory):
    """Every case, two at a time (each a separate process, in its own folder)."""
    from concurrent.futures import ThreadPoolExecutor
    base = tmp_path_factory.mktemp("bad")
    with ThreadPoolExecutor(max_workers=2) as pool:
        futures = {cid: pool.submit(run_case, c, valid, base / f"c{i:03d}")
                   for i, (cid, c) in enumerate(zip(IDS, CASES, strict=True))}
    return {cid: f.result() for cid, f in futures.items()}


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_bad_input_is_one_line_exit_2_and_leaves_nothing(case, outcomes):
    o = outcomes[case[0]]
    argv, err = o["argv"], o["stderr"]
    lines = err.strip().splitlines()
    assert "Traceback" not in err, (argv, err[-3000:])
    assert o["code"] == 2, (argv, o["code"], err[-2000:])
    assert len(lines) == 1, (argv, err)
    heads = (f"{case[2]}: error: ", "gear-sim: error: ")
    assert lines[0].startswith(heads), (argv, lines[0])
    assert not o["changed"], (argv, o["changed"])
    assert not Path("/proc/gear_sim_no_such").exists()
