import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from gear_sim_ros.apps.reports.study import run_study


@pytest.fixture(scope="module")
def study(tmp_path_factory, cfg):
    out = tmp_path_factory.mktemp("study")
    messages = []
    summary = run_study(out, cfg, settle_s=0.2, progress=messages.append)
    return out, summary, messages


def test_study_writes_every_figure_and_table(study):
    out, summary, messages = study
    for name in ("fig1_mesh_stiffness.png", "fig2_friction_coefficient.png",
                 "fig4_time_and_spectrum.png", "fig5_mesh_harmonics.png",
                 "fig6_sidebands.png", "study_table.csv", "study_table.json",
                 "conclusions.json"):
        assert (out / name).stat().st_size > 1000 or name.endswith(".json")
    # progress: one line per case, then the figures
    assert sum(m.startswith("[") for m in messages) == 9


def test_study_table_holds_every_case_and_physical_values(study):
    out, summary, _ = study
    rows = list(csv.DictReader((out / "study_table.csv").read_text().splitlines()))
    assert len(rows) == 3 * 3 * 6 * 3          # friction x severity x channel x harmonic
    for r in rows:
        mesh, lo, up = float(r["mesh_line"]), float(r["lower_sideband"]), float(r["upper_sideband"])
        if r["friction_model"] == "none" and r["channel"].endswith("_x"):
            assert mesh == lo == up == 0.0      # no friction, no OLOA motion
            continue
        assert mesh > 0
        if float(r["severity"]) == 0.0:
            assert max(lo, up) < 1e-5 * mesh    # no sidebands without a fault
        else:
            assert min(lo, up) > 0
    data = json.loads((out / "study_table.json").read_text())
    assert data["operating_point"]["mesh_hz"] == pytest.approx(1450.0)
    assert data["operating_point"]["coulomb_mu_used"] > 0


def test_conclusions_are_computed_not_asserted(study):
    out, summary, _ = study
    c = json.loads((out / "conclusions.json").read_text())
    assert set(c) == {"first_sidebands_rise_with_severity", "sideband_energy_rises_with_severity",
                      "ehl_raises_3rd_harmonic_sidebands_over_50pct",
                      "friction_raises_mesh_harmonics"}
    for v in c.values():
        assert isinstance(v["holds"], bool) and v["claim"]


@pytest.mark.system
def test_cli_help_and_bad_config(tmp_path):
    run = lambda *a: subprocess.run([sys.executable, "-m", "gear_sim_ros.cli", *a],  # noqa: E731
                                    capture_output=True, text=True, timeout=120)
    r = run("--help")
    assert r.returncode == 0 and "study" in r.stdout and "bench" in r.stdout
    bad = tmp_path / "bad.yaml"
    bad.write_text("gear_simulator:\n  ros__parameters:\n    severity: 1.5\n")
    r = run("study", "--config", str(bad), "--out", str(tmp_path / "o"))
    assert r.returncode == 2
    assert "severity = 1.5" in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    r = run("study", "--config", str(tmp_path / "missing.yaml"))
    assert r.returncode == 2 and "no such parameters file" in r.stderr


@pytest.mark.parametrize("kw,fragment", [({"channel": "foo"}, "channel = 'foo'"),
                                         ({"settle_s": -1.0}, "settle_s = -1.0"),
                                         ({"settle_s": float("nan")}, "settle_s = nan")])
def test_study_checks_its_arguments_before_creating_the_folder(tmp_path, cfg, kw, fragment):
    from gear_sim_ros.errors import ParameterError
    with pytest.raises(ParameterError, match=fragment):
        run_study(tmp_path / "o", cfg, **kw)
    assert not (tmp_path / "o").exists()


def test_study_reports_validity_modes_and_operating_range(study, cfg):
    out, summary, messages = study
    data = json.loads((out / "study_table.json").read_text())
    # the default point never loses contact
    assert set(data["contact_loss_samples"].values()) == {0}
    # the drive's speed loop is reported as such, not among the natural frequencies
    ctrl = data["speed_controller_mode_hz"]
    assert ctrl == pytest.approx(2.0 * (1 - 0.7 ** 2) ** 0.5, rel=0.01)
    assert min(data["natural_frequencies_hz"]) > 100.0
    # P_h = sqrt(w E* / (pi R)) over the path at w = F_n0 / (b eps_a / cos beta_b)
    lo, hi = data["operating_range"]["hertz_pressure_gpa"]
    assert 0.26 < lo < hi < 0.30
    assert any(m.startswith("operating point") and "GPa" in m for m in messages)
    # the residual grows from healthy (numerical floor) to broken
    res = data["residual_rms_below_6khz_ms2"]
    assert res["none/0"]["pinion_y"] < 1e-3 < res["none/0.5"]["pinion_y"]


def test_figure4_marks_the_broken_tooth_where_the_pinion_angle_puts_it(cfg):
    from gear_sim_ros.apps.study import run_case
    r = run_case(cfg, "none", 1.0, settle_s=0.5)
    fs, f_r = cfg.params.sample_rate, 25.0
    # 0.5 s at 25 rev/s is 12.5 revolutions: the record starts at pinion angle pi, so
    # tooth 0 (which enters at angle 0) enters half a revolution in, plus the DAQ
    # filter's delay (8 samples), and stays (eps_alpha + eps_beta) mesh periods
    g = cfg.params.geometry
    idx = np.flatnonzero(r.broken_in_mesh)
    assert idx[0] == pytest.approx(fs * 0.5 / f_r + 8, abs=2)
    duration = (g.eps_alpha + g.eps_beta) / (g.teeth_pinion * f_r)
    assert idx.size == pytest.approx(duration * fs, abs=2)
    assert np.all(np.diff(idx) == 1)
    # and that is where the vibration shows the missing tooth
    y = np.abs(r.signal[1])
    assert idx[0] <= np.argmax(y) <= idx[-1] + int(0.002 * fs)


def test_a_case_counts_the_contact_loss_of_its_record_only(cfg, monkeypatch):
    import gear_sim_ros.apps.study as study
    from gear_sim_ros.physics.simulator import GearboxSimulator

    class Lossy(GearboxSimulator):
        """Pretends 7 samples of every block lost contact (settle and record)."""

        def advance(self, n):
            block = super().advance(n)
            self.contact_loss_samples += 7
            return block

    monkeypatch.setattr(study, "GearboxSimulator", Lossy)
    assert study.run_case(cfg, "none", 0.0, settle_s=0.05).contact_loss_samples == 7
