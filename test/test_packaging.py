"""The package is laid out as ament_python expects, and CI runs the README's command."""

import re
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def readme_test_command():
    text = (ROOT / "README.md").read_text()
    block = re.search(r"# the tests.*?\n(.*?)\n```", text, re.S)
    assert block, "README has no tests quick-start block"
    return block.group(1).strip()


def test_ci_runs_the_readme_test_command():
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert readme_test_command() in ci


def test_ament_layout():
    assert (ROOT / "resource" / "gear_sim_ros").is_file()
    cfg = (ROOT / "setup.cfg").read_text()
    assert "script_dir=$base/lib/gear_sim_ros" in cfg
    assert "install_scripts=$base/lib/gear_sim_ros" in cfg
    pkg = ET.parse(ROOT / "package.xml").getroot()
    assert pkg.get("format") == "3"
    assert pkg.findtext("name") == "gear_sim_ros"
    assert pkg.find("export").findtext("build_type") == "ament_python"
    deps = {e.text for e in pkg.iter("exec_depend")}
    assert {"rclpy", "python3-numpy", "python3-scipy"} <= deps


def test_colcon_build_installs_every_executable_where_ros2_run_finds_it(tmp_path):
    """colcon build, then resolve executables as ``ros2 run`` does (ament index)."""
    import os
    import shutil
    import subprocess
    import sys
    ns = {}
    src = (ROOT / "setup.py").read_text()
    exec(compile(src.split("ament_build =")[0], "setup.py", "exec"), ns)   # the table only
    expected = set(ns["ROS_EXECUTABLES"]) | {"gear-sim"}
    ws = tmp_path / "ws"
    shutil.copytree(ROOT, ws / "src" / "gear_sim_ros",
                    ignore=shutil.ignore_patterns(".git", ".venv", "build", "install", "log",
                                                  "__pycache__", "*.mcap", "study_out"))
    colcon = shutil.which("colcon", path=os.path.dirname(sys.executable)) or "colcon"
    r = subprocess.run([colcon, "build"], cwd=ws, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    prefix = ws / "install" / "gear_sim_ros"
    lib = prefix / "lib" / "gear_sim_ros"
    assert {p.name for p in lib.iterdir()} >= expected
    assert (prefix / "share" / "gear_sim_ros" / "config" / "gear_sim.yaml").is_file()
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages"
            / "gear_sim_ros").is_file()
    site = next(prefix.glob("lib/python*/site-packages"))
    env = dict(os.environ, AMENT_PREFIX_PATH=str(prefix),
               PYTHONPATH=os.pathsep.join([str(site)] + sys.path))
    from ament_index_python.packages import get_package_prefix
    old = os.environ.get("AMENT_PREFIX_PATH")
    os.environ["AMENT_PREFIX_PATH"] = str(prefix)
    try:
        found = Path(get_package_prefix("gear_sim_ros"))
    finally:
        if old is None:
            del os.environ["AMENT_PREFIX_PATH"]
        else:
            os.environ["AMENT_PREFIX_PATH"] = old
    assert found == prefix
    for exe in ("study", "simulator", "pipeline", "analyze"):
        r = subprocess.run([str(found / "lib" / "gear_sim_ros" / exe),
                            "--help"], env=env, capture_output=True, text=True, timeout=120,
                           cwd=tmp_path)
        assert r.returncode == 0, (exe, r.stderr)
        assert "usage" in r.stdout.lower(), exe
