"""Every shipped file, used as a user uses it, on the installed package (colcon build).

* each node started with ``--params-file <share>/config/gear_sim.yaml``, the
  file that ships (v0.3's was refused by its own simulator);
* the three nodes of ``launch/pipeline.launch.py`` started with exactly the
  arguments ``ros2 launch`` gives them (read from the launch file itself,
  through the stand-ins of ``test_launch.py``: executable, node name, the
  parameters file, the launch file's own parameters written to a YAML file as
  launch_ros writes it), stopped as the launch file says (its on_exit
  handlers), and the recording counted;
* what ``ros2 param dump`` writes (read here through the node's parameter
  services, as ros2param does, and laid out as it lays it out) fed back with
  ``--params-file``: the node starts, and dumps the same again;
* every shipped scenario file and dataset spec, loaded by the command that
  takes it.

``ros2`` and ``launch`` are not installable here; what they do with these
files is done by hand in the same way (see the ROS notes for a local check
with the real ones).
"""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from test_launch import (  # noqa: F401  (fixtures)
    FAKE_SHARE,
    LaunchConfiguration,
    ParameterValue,
    arguments_of,
    exited,
    launched,
    nodes_of,
    setup_py,
    walk,
)
from test_packaging import PKG, colcon_install, vibration_count  # noqa: F401

from gear_sim_ros.apps import suites as S

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.install

#: the nodes and how each is seen to be up (a line on stderr)
NODES = {"simulator": r"simulating at", "diagnostics": r"indicators on gearbox/indicators",
         "recorder": r"recording \d+ topic", "detector": r"detector on \w+: windows"}


def shipped_params(inst) -> Path:
    p = inst.prefix / "share" / PKG / "config" / "gear_sim.yaml"
    assert p.is_file()
    return p


@pytest.mark.parametrize("node", sorted(NODES))
def test_each_node_starts_with_the_shipped_parameters_file(colcon_install, node,  # noqa: F811
                                                           tmp_path):
    inst = colcon_install
    args = ["--ros-args", "--params-file", str(shipped_params(inst))]
    if node == "simulator":
        r = inst.run(tmp_path, node, *args, "-p", "duration_s:=0.3")
        assert "duration_s reached" in r.stderr, r.stderr
        return
    if node == "recorder":
        args += ["-p", f"output:={tmp_path / 'r.mcap'}"]
    proc = inst.popen(tmp_path, node, *args)
    try:
        proc.wait_for_line(NODES[node])
        code = proc.stop(signal.SIGINT)
    finally:
        proc.kill()
    assert "Traceback" not in proc.err and " error: " not in proc.err, proc.err
    if node == "recorder":
        # up and honest: nothing was streamed, so the recording failed
        assert code == 3 and "no stream arrived" in proc.err, (code, proc.err)
    else:
        assert code == 0, (code, proc.err)


@pytest.mark.parametrize("scenario", sorted(p.name for p in (ROOT / "config").glob(
    "*scenario*.yaml")))
def test_each_shipped_scenario_runs_in_the_simulator(colcon_install, scenario,  # noqa: F811
                                                     tmp_path):
    inst = colcon_install
    path = inst.prefix / "share" / PKG / "config" / scenario
    r = inst.run(tmp_path, "simulator", "--ros-args", "--params-file", str(shipped_params(inst)),
                 "-p", f"scenario_file:={path}", "-p", "duration_s:=0.2",
                 "-p", "real_time_factor:=0.0")
    assert f"scenario {path}" in r.stderr, r.stderr


@pytest.mark.parametrize("spec", sorted(p.name for p in (ROOT / "config").glob("*spec*.yaml")))
def test_each_shipped_dataset_spec_plans(colcon_install, spec, tmp_path):  # noqa: F811
    inst = colcon_install
    path = inst.prefix / "share" / PKG / "config" / spec
    r = inst.run(tmp_path, "dataset", str(path), "--out", str(tmp_path / "ds"), "--dry-run")
    assert "case(s) in" in r.stderr and not (tmp_path / "ds").exists(), r.stderr


def test_a_shipped_suite_builds_and_scores_from_the_install(colcon_install, tmp_path):  # noqa: F811
    """`score --suite` finds the suites the install ships (config/benchmarks), from outside
    the source tree, and its smoke subset builds and scores there."""
    inst = colcon_install
    assert sorted(p.name for p in (inst.prefix / "share" / PKG / "config" / "benchmarks")
                  .glob("*.yaml")) == sorted(p.name for p in (ROOT / "config" / "benchmarks")
                                             .glob("*.yaml"))
    r = inst.run(tmp_path, "score", "--suite", "paper", "--smoke", "--workers", "0",
                 "--out", "report")
    label = S.load_suite("paper", smoke=True).label          # paper-vVERSION-smoke
    assert f"suite {label}" in r.stderr, r.stderr[-2000:]
    assert (tmp_path / "suites" / label / "manifest.parquet").is_file()
    assert (tmp_path / "report" / "summary.json").is_file()


# --- the launch file's nodes, started as ros2 launch starts them ----------------------------
def _value(v, launch_args: dict):
    """A launch substitution (or ParameterValue of one) evaluated as launch does."""
    if isinstance(v, ParameterValue):
        raw = _value(v.value, launch_args)
        if v.value_type is bool:
            return raw.lower() == "true"
        return v.value_type(raw) if v.value_type else yaml.safe_load(raw)
    if isinstance(v, LaunchConfiguration):
        return launch_args[v.variable_name]
    return v


def launch_commands(ld, inst, launch_args: dict, tmp: Path) -> dict:
    """executable -> (argv, node) as launch_ros builds them (ros2 launch's command lines
    read ``<exe> --ros-args -r __node:=NAME --params-file FILE...``)."""
    share = str(inst.prefix / "share" / PKG)
    out = {}
    for n in nodes_of(ld):
        exe, name = n.kwargs["executable"], n.kwargs["name"]
        argv = ["--ros-args", "-r", f"__node:={name}"]
        for i, entry in enumerate(n.kwargs.get("parameters", [])):
            if isinstance(entry, dict):
                params = {k: _value(v, launch_args) for k, v in entry.items()}
                f = tmp / f"launch_params_{exe}_{i}"
                f.write_text(yaml.dump({"/**": {"ros__parameters": params}},
                                       default_flow_style=False))
                argv += ["--params-file", str(f)]
            else:
                argv += ["--params-file",
                         str(_value(entry, launch_args)).replace(FAKE_SHARE, share)]
        out[exe] = (argv, n)
    return out


def test_the_launch_files_nodes_record_every_block_with_its_defaults(
        colcon_install, launched, tmp_path):  # noqa: F811
    """ros2 launch gear_sim_ros pipeline.launch.py output:=X duration_s:=2.0, by hand."""
    inst = colcon_install
    args = {k: a.default_value for k, a in arguments_of(launched).items()}
    args.update(output=str(tmp_path / "x.mcap"), duration_s="2.0")
    cmds = launch_commands(launched, inst, args, tmp_path)
    assert sorted(cmds) == ["diagnostics", "recorder", "simulator"]
    # launch starts them in the launch file's order, all at once
    procs = {exe: inst.popen(tmp_path, exe, *argv) for exe, (argv, _n) in cmds.items()}
    try:
        sim = procs["simulator"]
        sim.p.wait(timeout=180)
        after = cmds["simulator"][1].kwargs["on_exit"](exited(sim.p.returncode), None)
        grace = next(float(o.period) for o in walk(after) if hasattr(o, "period"))
        time.sleep(grace)                       # the launch file's TimerAction, as launch runs it
        codes = {exe: p.stop(signal.SIGINT) for exe, p in procs.items() if exe != "simulator"}
    finally:
        for p in procs.values():
            p.kill()
    for exe, p in procs.items():
        assert "Traceback" not in p.err, (exe, p.err)
    assert sim.p.returncode == 0, sim.err
    assert codes == {"diagnostics": 0, "recorder": 0}, {k: procs[k].err for k in codes}
    assert "200 blocks, 0 gap(s) (0 samples missing): recording complete" in \
        procs["recorder"].err, procs["recorder"].err
    assert vibration_count(tmp_path / "x.mcap") == 200
    for exe, (_argv, n) in cmds.items():        # each ended as its on_exit accepts
        n.kwargs["on_exit"](exited(procs[exe].p.returncode), None)


def test_a_launch_whose_simulator_is_refused_ends_with_an_error(
        colcon_install, launched, tmp_path):  # noqa: F811
    """A bad parameters file for the launch: the simulator exits 2, and its on_exit handler
    ends the launch with an error (ros2 launch exits 1) instead of a clean shutdown."""
    inst = colcon_install
    bad = tmp_path / "bad.yaml"
    bad.write_text("gear_simulator:\n  ros__parameters:\n    severity: 2.0\n")
    args = {k: a.default_value for k, a in arguments_of(launched).items()}
    args.update(params_file=str(bad), output=str(tmp_path / "x.mcap"), duration_s="2.0")
    argv, node = launch_commands(launched, inst, args, tmp_path)["simulator"]
    r = subprocess.run(inst.command("simulator", *argv), cwd=tmp_path, env=inst.env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "severity = 2.0 is not allowed" in r.stderr, r.stderr
    with pytest.raises(RuntimeError, match="the simulator exited with code 2"):
        node.kwargs["on_exit"](exited(r.returncode), None)


# --- ros2 param dump, fed back -----------------------------------------------------------------
def param_dump(node_name: str, timeout: float = 60.0) -> dict:
    """What ``ros2 param dump NODE`` prints, as a mapping: every parameter of the node
    (list_parameters, then get_parameters), dotted names nested, under the node's full
    name and ``ros__parameters``."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import parameter_value_to_python
    from rclpy.parameter_client import AsyncParameterClient
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    node = rclpy.create_node("param_dump_probe", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        client = AsyncParameterClient(node, node_name)
        end = time.monotonic() + timeout
        while not client.services_are_ready():
            assert time.monotonic() < end, f"no parameter services of {node_name}"
            ex.spin_once(timeout_sec=0.1)

        def call(fut):
            ex.spin_until_future_complete(fut, timeout_sec=30.0)
            assert fut.done(), "no answer from the parameter services"
            return fut.result()
        names = sorted(call(client.list_parameters()).result.names)
        values = call(client.get_parameters(names)).values
        dump: dict = {}
        for name, v in zip(names, values, strict=True):
            d = dump
            *groups, key = name.split(".")
            for g in groups:
                d = d.setdefault(g, {})
            d[key] = parameter_value_to_python(v)
        return {"/" + node_name: {"ros__parameters": dump}}
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)


@pytest.mark.parametrize("node,name,grade", [("simulator", "gear_simulator", None),
                                             ("simulator", "gear_simulator", 6),
                                             ("diagnostics", "gear_diagnostics", None),
                                             ("recorder", "gear_recorder", None),
                                             ("detector", "gear_detector", None)])
def test_a_param_dump_fed_back_starts_the_node_and_dumps_the_same(colcon_install, node, name,  # noqa: F811,E501
                                                                  grade, tmp_path):
    """The dump holds every value in use (a grade's drawn deviations among them: the
    same gear pair starts from the dump alone)."""
    inst = colcon_install
    extra = {"recorder": ["-p", f"output:={tmp_path / 'a.mcap'}"]}.get(node, [])
    if grade is not None:
        extra = ["-p", f"gears.accuracy_grade:={grade}", "-p", "gears.gear_seed:=3"]

    def dump_of(*args) -> dict:
        proc = inst.popen(tmp_path, node, "--ros-args", *args)
        try:
            # a fresh install compiles the load-sharing integrator on its first start
            proc.wait_for_line(NODES[node], timeout=120.0 if grade is None else 400.0)
            return param_dump(name)
        finally:
            proc.stop(signal.SIGINT)
            proc.kill()
    first = dump_of("--params-file", str(shipped_params(inst)), *extra)
    f = tmp_path / "dump.yaml"
    f.write_text(yaml.dump(first, default_flow_style=False))
    if node == "recorder":
        (tmp_path / "a.mcap").unlink()           # the dump names the same output
    second = dump_of("--params-file", str(f))
    assert second == first
    if node == "simulator":
        p = first["/gear_simulator"]["ros__parameters"]
        # the solid-disc inertias are values in the dump, not a sentinel
        assert p["model"]["inertia_pinion"] == pytest.approx(7.45e-4, rel=2e-3)
        assert p["coulomb_mu_mode"] == "mean_ehl" and 0 <= p["coulomb_mu"] <= 0.5
        # the gear pair's runout and per-tooth deviations are values too: zeros for the
        # shipped ideal gears, the draw of grade and seed otherwise
        from gear_sim_ros.physics.deviations import draw
        from gear_sim_ros.physics.geometry import GearGeometry
        gears = p["gears"]
        pitch = np.asarray(gears["gear_cumulative_pitch_um"])
        if grade is None:
            assert gears["accuracy_grade"] == "ideal" and not pitch.any()
            assert gears["eccentricity_pinion_um"] == 0.0
        else:
            want = draw(GearGeometry.from_table(**p["geometry"]), grade, 3)
            np.testing.assert_allclose(pitch, want.gear.cumulative_pitch * 1e6, rtol=1e-12)
            assert gears["eccentricity_pinion_um"] == pytest.approx(
                want.pinion.eccentricity * 1e6, rel=1e-12)
