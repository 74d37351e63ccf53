"""launch/pipeline.launch.py, checked without ``launch`` and ``launch_ros``.

They are not installable here (no PyPI wheels), so the launch file is executed
against small stand-ins of the standard API that record what it asks for; the
records are then checked against the package itself: the executables that
setup.py installs, the nodes' names and parameter tables, the parameters file
that ships. What a real ``ros2 launch`` adds (processes, DDS) is the job of the
executables' own tests.
"""

import ast
import inspect
import os
import runpy
import sys
import types
from glob import glob
from pathlib import Path

import pytest
from test_packaging import colcon_install  # noqa: F401  (one build for both modules)

ROOT = Path(__file__).resolve().parents[1]
LAUNCH_FILE = ROOT / "launch" / "pipeline.launch.py"
FAKE_SHARE = "/FAKE_PREFIX/share/gear_sim_ros"
#: the executables the launch file starts, with the node names it gives them
EXPECTED_NODES = {"simulator": "gear_simulator", "diagnostics": "gear_diagnostics",
                  "recorder": "gear_recorder"}


# --- stand-ins for the standard launch / launch_ros / ament_index_python API -------

class Substitution:
    pass


class LaunchConfiguration(Substitution):
    def __init__(self, variable_name, *, default=None):
        assert isinstance(variable_name, str)
        self.variable_name = variable_name
        self.default = default

    def __repr__(self):
        return f"LaunchConfiguration({self.variable_name!r})"


class ParameterValue:
    def __init__(self, value, *, value_type=None):
        assert value_type in (None, bool, int, float, str), value_type
        self.value = value
        self.value_type = value_type


class Action:
    pass


class DeclareLaunchArgument(Action):
    def __init__(self, name, *, default_value=None, description=None, choices=None):
        assert isinstance(name, str)
        self.name = name
        self.default_value = default_value
        self.description = description


class Shutdown(Action):
    def __init__(self, *, reason="reason not given"):
        self.reason = reason


class TimerAction(Action):
    def __init__(self, *, period, actions, cancel_on_shutdown=True):
        assert float(period) >= 0
        assert all(isinstance(a, Action) for a in actions)
        self.period = period
        self.actions = list(actions)


#: keyword arguments of launch_ros.actions.Node (and the ExecuteProcess ones it passes on)
NODE_KWARGS = {"executable", "package", "name", "namespace", "exec_name", "parameters",
               "remappings", "ros_arguments", "arguments", "output", "emulate_tty",
               "on_exit", "respawn", "respawn_delay", "additional_env", "cwd", "prefix",
               "sigterm_timeout", "sigkill_timeout", "log_cmd"}


class Node(Action):
    def __init__(self, **kwargs):
        unknown = set(kwargs) - NODE_KWARGS
        assert not unknown, f"launch_ros.actions.Node has no argument {sorted(unknown)}"
        assert "executable" in kwargs
        self.kwargs = kwargs


class LaunchDescription:
    def __init__(self, initial_entities=None):
        self.entities = list(initial_entities or [])
        assert all(isinstance(e, Action) for e in self.entities)

    def add_action(self, action):
        assert isinstance(action, Action)
        self.entities.append(action)


def get_package_share_directory(package_name):
    assert package_name == "gear_sim_ros", package_name
    return FAKE_SHARE


def _module(name, **attrs):
    m = types.ModuleType(name)
    m.__dict__.update(attrs)
    return m


def fake_modules():
    """Only names that exist in the real packages; a misspelt import fails here too."""
    actions = _module("launch.actions", DeclareLaunchArgument=DeclareLaunchArgument,
                      Shutdown=Shutdown, TimerAction=TimerAction)
    substitutions = _module("launch.substitutions", LaunchConfiguration=LaunchConfiguration)
    launch = _module("launch", LaunchDescription=LaunchDescription, actions=actions,
                     substitutions=substitutions, Substitution=Substitution, Action=Action)
    ros_actions = _module("launch_ros.actions", Node=Node)
    descriptions = _module("launch_ros.parameter_descriptions", ParameterValue=ParameterValue)
    launch_ros = _module("launch_ros", actions=ros_actions,
                         parameter_descriptions=descriptions)
    packages = _module("ament_index_python.packages",
                       get_package_share_directory=get_package_share_directory)
    ament = _module("ament_index_python", packages=packages)
    return {"launch": launch, "launch.actions": actions, "launch.substitutions": substitutions,
            "launch_ros": launch_ros, "launch_ros.actions": ros_actions,
            "launch_ros.parameter_descriptions": descriptions, "ament_index_python": ament,
            "ament_index_python.packages": packages}


# --- what the package declares -------------------------------------------------------

@pytest.fixture(scope="module")
def setup_py():
    """setup.py's ``setup()`` arguments and its namespace, without setuptools doing anything."""
    captured = {}
    fake = _module("setuptools", setup=lambda **kw: captured.update(kw),
                   find_packages=lambda *a, **k: [])
    saved = {k: sys.modules.get(k) for k in ("setuptools",)}
    argv, cwd = sys.argv, os.getcwd()
    sys.modules["setuptools"] = fake
    sys.argv = ["setup.py"]
    os.chdir(ROOT)                  # setup.py's globs are relative, as setup.py is always run
    try:
        ns = runpy.run_path(str(ROOT / "setup.py"))
    finally:
        os.chdir(cwd)
        sys.argv = argv
        for k, v in saved.items():
            if v is None:
                sys.modules.pop(k, None)
            else:
                sys.modules[k] = v
    return captured, ns


@pytest.fixture(scope="module")
def launched(setup_py):
    """The launch file's description, built against the stand-ins."""
    saved = {k: sys.modules.get(k) for k in fake_modules()}
    sys.modules.update(fake_modules())
    try:
        ns = runpy.run_path(str(LAUNCH_FILE))
        ld = ns["generate_launch_description"]()
    finally:
        for k, v in saved.items():
            if v is None:
                sys.modules.pop(k, None)
            else:
                sys.modules[k] = v
    assert isinstance(ld, LaunchDescription)
    return ld


def walk(obj):
    """Every object inside ``obj`` (lists, dicts, ParameterValues, actions' arguments)."""
    yield obj
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from walk(k)
            yield from walk(v)
    elif isinstance(obj, (list, tuple)):
        for v in obj:
            yield from walk(v)
    elif isinstance(obj, ParameterValue):
        yield from walk(obj.value)
    elif isinstance(obj, Node):
        yield from walk(obj.kwargs)
    elif isinstance(obj, TimerAction):
        yield from walk(obj.actions)


def nodes_of(ld):
    return [e for e in ld.entities if isinstance(e, Node)]


def arguments_of(ld):
    return {e.name: e for e in ld.entities if isinstance(e, DeclareLaunchArgument)}


def parameter_types(executable: str) -> dict:
    """name -> type of every parameter the node behind ``executable`` declares."""
    from gear_sim_ros.config import read_parameters
    from gear_sim_ros.parameters import DIAGNOSTICS, RECORDER, STREAM, condition_specs, fixed_specs
    values, _ = read_parameters(None)
    if executable == "simulator":
        teeth = int(values["geometry"]["teeth_pinion"])
        specs = condition_specs(teeth) + STREAM + tuple(fixed_specs())
    else:
        specs = {"diagnostics": DIAGNOSTICS, "recorder": RECORDER}[executable]
    return {s.name: s.type for s in specs}


# --- the tests -------------------------------------------------------------------------

def test_the_launch_file_parses_and_defines_generate_launch_description():
    tree = ast.parse(LAUNCH_FILE.read_text(), str(LAUNCH_FILE))
    names = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert "generate_launch_description" in names
    # the standard API only: launch, launch_ros, ament_index_python and the stdlib
    imported = set()
    for n in ast.walk(tree):
        if isinstance(n, ast.Import):
            imported |= {a.name.split(".")[0] for a in n.names}
        elif isinstance(n, ast.ImportFrom):
            imported.add(n.module.split(".")[0])
    assert imported <= {"launch", "launch_ros", "ament_index_python", "os"}, imported


def test_every_executable_exists_with_the_nodes_own_name(launched, setup_py):
    _, ns = setup_py
    nodes = nodes_of(launched)
    assert sorted(n.kwargs["executable"] for n in nodes) == sorted(EXPECTED_NODES)
    for n in nodes:
        exe = n.kwargs["executable"]
        assert n.kwargs.get("package") == "gear_sim_ros"
        assert exe in ns["ROS_EXECUTABLES"], f"setup.py installs no executable {exe!r}"
        assert n.kwargs.get("name") == EXPECTED_NODES[exe]
        assert n.kwargs.get("output") == "screen"


def test_the_names_are_the_nodes_default_names(launched, setup_py):
    """A renamed node would no longer read its section of the parameters file."""
    pytest.importorskip("rclpy")
    import importlib

    import yaml
    from rclpy.node import Node as RclpyNode
    _, ns = setup_py
    sections = yaml.safe_load((ROOT / "config" / "gear_sim.yaml").read_text())
    for n in nodes_of(launched):
        exe = n.kwargs["executable"]
        assert exe in ns["ROS_EXECUTABLES"], f"setup.py installs no executable {exe!r}"
        module, _, attr = ns["ROS_EXECUTABLES"][exe].partition(":")
        assert callable(getattr(importlib.import_module(module), attr)), exe
        # the node class: in the entry point's module, or (behind a light entry
        # module) in gear_sim_ros.ros.<exe>_node
        for name in (module, f"gear_sim_ros.ros.{exe}_node"):
            mod = importlib.import_module(name)
            classes = [c for c in vars(mod).values() if inspect.isclass(c)
                       and issubclass(c, RclpyNode) and c.__module__ == mod.__name__]
            if len(classes) == 1:
                break
        assert len(classes) == 1, (exe, module, classes)
        default = inspect.signature(classes[0].__init__).parameters["name"].default
        assert n.kwargs["name"] == default, (exe, default)
    simulator = next(n for n in nodes_of(launched) if n.kwargs["executable"] == "simulator")
    assert simulator.kwargs["name"] in sections, sorted(sections)


def test_every_parameter_set_exists_in_the_nodes_table_with_its_type(launched):
    from gear_sim_ros.config import read_parameters
    file_values, _ = read_parameters(None)
    for n in nodes_of(launched):
        exe = n.kwargs["executable"]
        types_ = parameter_types(exe)
        files = 0
        for entry in n.kwargs.get("parameters", []):
            if isinstance(entry, LaunchConfiguration):
                assert entry.variable_name == "params_file"
                files += 1
                continue
            assert isinstance(entry, dict), entry
            for name, value in entry.items():
                known = name in types_ or (exe == "simulator" and name in file_values)
                assert known, f"{exe}: no parameter {name!r}; it has {sorted(types_)}"
                want = types_.get(name) or type(file_values[name])
                if isinstance(value, ParameterValue):
                    got = value.value_type
                    # a substitution without a type is read as YAML: "" would be null
                    assert got is want, f"{exe}.{name}: value_type {got}, the node wants {want}"
                else:
                    assert type(value) is want, f"{exe}.{name} = {value!r}: wants {want}"
        assert files == 1, f"{exe}: the parameters file is not passed"


def test_every_launch_argument_is_declared_and_used(launched):
    declared = arguments_of(launched)
    assert {"output", "duration_s", "scenario_file", "params_file"} <= set(declared)
    used = {o.variable_name for e in launched.entities for o in walk(e)
            if isinstance(o, LaunchConfiguration) and not isinstance(e, DeclareLaunchArgument)}
    assert used == set(declared), (sorted(used), sorted(declared))
    # each argument reaches the parameter of the same name (params_file: every node)
    for n in nodes_of(launched):
        for entry in n.kwargs.get("parameters", []):
            if isinstance(entry, dict):
                for name, value in entry.items():
                    for o in walk(value):
                        if isinstance(o, LaunchConfiguration):
                            assert o.variable_name == name
    recorder = next(n for n in nodes_of(launched) if n.kwargs["executable"] == "recorder")
    assert "output" in next(p for p in recorder.kwargs["parameters"] if isinstance(p, dict))
    # the defaults are valid values of their parameters
    assert float(declared["duration_s"].default_value) >= 0
    assert declared["output"].default_value == "" and declared["scenario_file"].default_value == ""


def test_the_default_params_file_is_the_one_that_ships(launched, setup_py):
    captured, _ = setup_py
    default = arguments_of(launched)["params_file"].default_value
    assert isinstance(default, str) and default.startswith(FAKE_SHARE + "/"), default
    rel = os.path.relpath(default, FAKE_SHARE)              # config/gear_sim.yaml
    shipped = {os.path.join(dest, os.path.basename(f))
               for dest, files in captured["data_files"] for f in files}
    assert os.path.join("share/gear_sim_ros", rel) in shipped, sorted(shipped)
    assert (ROOT / rel).is_file()


def test_the_launch_file_ships(setup_py):
    captured, _ = setup_py
    dests = {dest: files for dest, files in captured["data_files"]}
    assert "launch/pipeline.launch.py" in dests.get("share/gear_sim_ros/launch", []), dests
    assert sorted(glob(str(ROOT / "launch" / "*.launch.py"))) == [str(LAUNCH_FILE)]


def exited(code):
    """launch.events.process.ProcessExited, as much of it as an on_exit handler reads."""
    return types.SimpleNamespace(returncode=code, process_name="x-1", pid=1)


def test_the_simulator_stops_the_launch_when_it_is_done(launched):
    sim = next(n for n in nodes_of(launched) if n.kwargs["executable"] == "simulator")
    on_exit = sim.kwargs.get("on_exit")
    # an on_exit callable (launch calls it with the ProcessExited event and the context)
    assert callable(on_exit), on_exit
    after = on_exit(exited(0), None)
    assert any(isinstance(o, Shutdown) for o in walk(after)), after
    timer = next(o for o in walk(after) if isinstance(o, TimerAction))
    assert float(timer.period) > 0          # the recorder's grace period
    # the stream waits for the two subscribers of the vibration topic
    params = next(p for p in sim.kwargs["parameters"] if isinstance(p, dict))
    assert params.get("wait_for_subscribers") == 2


@pytest.mark.parametrize("code", [1, 2, 3, -2])
def test_a_node_that_fails_ends_the_launch_with_an_error_naming_it(launched, code):
    """launch turns an exception in an event handler into its exit code 1, after
    shutting everything down: the simulator dying at start (bad parameters) or the
    recorder's incomplete recording must not end in a launch that says 0."""
    for n in nodes_of(launched):
        on_exit = n.kwargs.get("on_exit")
        assert callable(on_exit), n.kwargs["executable"]
        with pytest.raises(RuntimeError) as e:
            on_exit(exited(code), None)
        assert f"exited with code {code}" in str(e.value)
        assert n.kwargs["executable"].rstrip("s") in str(e.value)   # names the node
        if n.kwargs["executable"] != "simulator":
            assert on_exit(exited(0), None) is None                 # a clean stop: nothing


@pytest.mark.install
def test_colcon_build_installs_the_launch_file(colcon_install):  # noqa: F811 (a fixture)
    prefix = colcon_install.prefix
    assert (prefix / "share" / "gear_sim_ros" / "launch" / "pipeline.launch.py").is_file()

