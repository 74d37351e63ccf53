"""Clean stops: every signal pattern at every phase of a pipeline's life.

A clean stop is exit 0, no traceback, and a finished recording. Each pattern
runs once per phase here; ``test/stress_signals.py`` runs each 30 times.
"""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from signals_harness import PATTERNS, PHASES, stop_once  # noqa: E402

pytestmark = pytest.mark.system


@pytest.mark.parametrize("phase", PHASES)
@pytest.mark.parametrize("pattern", PATTERNS)
def test_stop_is_clean(pattern, phase, tmp_path):
    r = stop_once(pattern, phase, tmp_path / "run.mcap")
    assert r["clean"], (r["problems"], r["stderr"][-3000:])
    if phase == "stream":
        assert r["file"] == "finished"
        assert "recording complete" in r["stderr"]
