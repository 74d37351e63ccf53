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
