"""The report of ``gear-sim score``: the cases scored on the engine, and the report of
:mod:`gear_sim_ros.apps.score_report` written (``scores.csv``, ``summary.json``,
``summary.md``) and drawn (``scores.png``, ``roc_by_severity.png``)."""

from __future__ import annotations

import csv
import hashlib
import os
import sys
from collections.abc import Callable, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from ...analysis.scoring import window_labels
from ...dataset.reader import Dataset
from ...dataset.rows import row_hash
from ...jsonfile import write_json
from ..prognose import (
    PROGNOSER_BASELINES,
    is_history,
    is_prognoser,
    markdown_lines,
    protocol_lines,
    score_histories,
    score_unit,
    unit_jobs,
)
from ..score import (
    BASELINES,
    CaseScore,
    Protocol,
    ScoreError,
    case_onset,
    score_case,
    score_healthy_case,
    splits,
)
from ..score_report import SPLITS, build_report


def run_scoring(dataset_dir: str | os.PathLike, detectors: Sequence[str] | None, out_dir: str,
                proto: Protocol | None = None, *, workers: int | None = None,
                scheduler: str | None = None,
                say: Callable[[str], object] = lambda m: None,
                suite: dict | None = None, verified: bool = False,
                healthy: Sequence[dict] = ()) -> dict:
    """Score ``detectors`` over a dataset; writes the report into ``out_dir``; None: the
    baselines (on a degradation history, its unit prognosers' too). ``suite``
    (name, version, smoke, label): the benchmark suite the dataset is, for the report.
    ``verified``: the caller has just built the dataset or checked its files against the
    manifest (``gear-sim score --suite`` after its run), so they are not hashed again.
    ``healthy``: the spec rows of a suite's healthy supplement (apps.suites), simulated
    and scored on the engine as they run, for the false alarms."""
    proto = proto or Protocol()
    from ..engine import Engine
    proto.check()
    if detectors is not None and not detectors:
        raise ScoreError("no detector to score")
    _cwd_on_path()
    # unknown names fail before anything runs
    prognosers = list(dict.fromkeys(d for d in detectors or () if is_prognoser(d)))
    # absolute: a worker of an existing cluster runs in another folder
    dataset_dir = Path(dataset_dir).absolute()
    ds, rows = complete_rows(dataset_dir)
    history = is_history(rows)
    if prognosers and not history:
        raise ScoreError(f"{prognosers[0]}: a unit prognoser (snapshot(operating_h)) scores "
                         f"a degradation history only, and {dataset_dir} is not one")
    if healthy and history:
        raise ScoreError("a healthy supplement is for a detection dataset, not a history")
    if not verified:
        check_files(ds, dataset_dir)
    if detectors is None:
        detectors = list(BASELINES)
        prognosers = list(PROGNOSER_BASELINES) if history else []
    # a name given twice is scored once
    detectors = list(dict.fromkeys(d for d in detectors if d not in prognosers))
    data = dataset_record(ds, dataset_dir, rows, suite)
    first = ds.spec_row(int(rows[0]["case"]))["parameters"]     # one read of its MCAP
    teeth = _teeth(first)
    _check_channels(first, proto, teeth)
    jobs = [{"path": str(dataset_dir / r["file"]), "case_id": r["case_id"],
             "sample_rate_hz": r["sample_rate_hz"], "speed_rpm": r["speed_rpm"],
             "load_torque_nm": r["load_torque_nm"],
             "protocol": asdict(proto), "detectors": list(detectors), **teeth} for r in rows]
    for line in proto.lines() + data_lines(data):
        say(line)
    split = splits(rows, proto.calibration_fraction)
    with Engine(workers=workers, scheduler=scheduler) as engine:
        scored = _score_cases(engine, jobs if detectors else [], rows, split, say)
        extra = _score_supplement(engine, healthy, detectors, proto, teeth, say) \
            if healthy and detectors else []
        units = _score_units(engine, unit_jobs(
            rows, {j["case_id"]: j["path"] for j in jobs},
            {"protocol": asdict(proto), "prognosers": prognosers, **teeth})
            if prognosers else [], say)
    if history:
        # a degradation history: every snapshot is faulty, so no detection report; the
        # remaining useful life instead (apps.prognose)
        prog = score_histories(scored, list(detectors), proto.calibration_fraction, units)
        report = {"protocol": asdict(proto),
                  "protocol_text": history_protocol(proto),
                  "detectors": {}, "cases": [], "errors": prog["errors"],
                  "sample_rate_hz": float(rows[0]["sample_rate_hz"]), "prognostics": prog}
    else:
        report = build_report(scored, list(detectors), proto, extra)
    if extra:
        data["healthy_supplement"] = rec = supplement_record(extra, proto)
        say(supplement_line(rec))
    report["dataset"] = data
    write_report(report, Path(out_dir))
    return report




def _cwd_on_path() -> None:
    """A user's module in the current folder importable here (the console script's
    sys.path does not hold the folder) and on the local cluster's workers (PYTHONPATH),
    before the detectors' names are loaded."""
    cwd = os.getcwd()
    if cwd not in os.environ.get("PYTHONPATH", "").split(os.pathsep):
        os.environ["PYTHONPATH"] = os.pathsep.join(
            p for p in (cwd, os.environ.get("PYTHONPATH", "")) if p)
    if cwd not in sys.path:
        sys.path.insert(0, cwd)


def _score_cases(engine: Any, jobs: list[dict], rows: list[dict], split: dict,
                 say: Callable[[str], object]) -> list[CaseScore]:
    """Every case's job on the engine (none: the rows unscored, for a history's units)."""
    if not jobs:
        empty = np.zeros(0, dtype=np.int64)
        return [CaseScore(r, split[r["case_id"]], case_onset(r), empty, empty, empty, {})
                for r in rows]
    cases: list[CaseScore | None] = [None] * len(rows)
    say(f"scoring {len(rows)} cases x {len(jobs[0]['detectors'])} detector(s) on "
        f"{engine.describe()}")
    for done, o in enumerate(engine.map(score_case, jobs,
                                        keys=[j["case_id"] for j in jobs]), 1):
        if not o.ok:
            raise ScoreError(f"{jobs[o.index]['case_id']}: {o.error}")
        r = rows[o.index]
        res: Any = o.result
        starts, ends = np.array(res["starts"]), np.array(res["ends"])
        onset = case_onset(r)
        cases[o.index] = CaseScore(r, split[r["case_id"]],
                                   onset, starts, ends, window_labels(starts, ends, onset),
                                   res["detectors"])
        say(f"[{done}/{len(rows)}] {r['case_id']}")
    return [c for c in cases if c is not None]


def _score_supplement(engine: Any, rows: Sequence[dict], detectors: Sequence[str],
                      proto: Protocol, teeth: dict,
                      say: Callable[[str], object]) -> list[CaseScore]:
    """Every case of a suite's healthy supplement simulated and scored on the engine (one
    job a case; nothing stored), as healthy cases of the split ``supplement``; each
    result keeps its ``samples_sha256``."""
    from ...dataset import case_id
    jobs = [{"row": r, "case_id": case_id(r), "sample_rate_hz": r["sample_rate_hz"],
             "speed_rpm": r["condition"].get("speed_rpm"),
             "load_torque_nm": r["condition"].get("load_torque_nm"),
             "protocol": asdict(proto), "detectors": list(detectors), **teeth} for r in rows]
    hours = sum(r["samples"] / r["sample_rate_hz"] for r in rows) / 3600
    say(f"healthy supplement: simulating and scoring {len(rows)} cases ({hours:.2f} h, not "
        f"stored) x {len(detectors)} detector(s) on {engine.describe()}")
    cases: list[CaseScore | None] = [None] * len(rows)
    for done, o in enumerate(engine.map(score_healthy_case, jobs,
                                        keys=[f"healthy-{j['case_id']}" for j in jobs]), 1):
        if not o.ok:
            raise ScoreError(f"healthy supplement {jobs[o.index]['case_id']}: {o.error}")
        res: Any = o.result
        starts, ends = np.array(res["starts"]), np.array(res["ends"])
        row = {"case_id": jobs[o.index]["case_id"], "row_hash": row_hash(rows[o.index]),
               "samples_sha256": res["samples_sha256"], "case": o.index}
        cases[o.index] = CaseScore(row, "supplement", None, starts, ends,
                                   window_labels(starts, ends, None), res["detectors"])
        if done % 10 == 0 or done == len(rows):
            say(f"[{done}/{len(rows)}] healthy supplement")
    return [c for c in cases if c is not None]


def supplement_record(cases: Sequence[CaseScore], proto: Protocol) -> dict:
    """The healthy supplement as the report's ``dataset`` names it: its cases, the
    healthy hours of its windows and its hash (sha256 over each case's index, row hash
    and the sha256 of the samples its detectors saw, in case order): two reports with
    the same supplement hash scored the same samples."""
    h = hashlib.sha256(b"gear_sim_ros healthy supplement 1\n")
    for c in sorted(cases, key=lambda c: int(c.row["case"])):
        h.update(f"{c.row['case']} {c.row['row_hash']} {c.row['samples_sha256']}\n".encode())
    windows = sum(int(c.starts.size) for c in cases)
    return {"cases": len(cases), "healthy_hours": windows * proto.hop_s / 3600,
            "hash": h.hexdigest()}


def supplement_line(rec: dict) -> str:
    return (f"  healthy supplement: {rec['cases']} healthy cases simulated as scored, not "
            f"stored ({rec['healthy_hours']:.3f} h of windows, for the false alarms), hash "
            f"{rec['hash'][:16]}")


def _score_units(engine: Any, jobs: list[dict], say: Callable[[str], object]) -> list[dict]:
    """Every unit's job of the unit prognosers on the engine, one unit a job."""
    if not jobs:
        return []
    say(f"scoring {len(jobs)} units x {len(jobs[0]['prognosers'])} unit prognoser(s) on "
        f"{engine.describe()}")
    out = []
    for done, o in enumerate(engine.map(score_unit, jobs,
                                        keys=[f"unit-{j['unit']}" for j in jobs]), 1):
        if not o.ok:
            raise ScoreError(f"unit {jobs[o.index]['unit']}: {o.error}")
        out.append(o.result)
        say(f"[{done}/{len(jobs)}] unit {jobs[o.index]['unit']}")
    return out


def history_protocol(proto: Protocol) -> list[str]:
    """The protocol's lines for a degradation history: the windows and the channel, then
    the prognostics' (no thresholds for false alarms, no delay, no NAB)."""
    return proto.lines(detection=False) + protocol_lines(proto.calibration_fraction)


def complete_rows(dataset_dir: str | os.PathLike) -> tuple[Dataset, list[dict]]:
    """A dataset folder and its complete cases' rows (ScoreError if it has none)."""
    from ...dataset import load
    ds = load(dataset_dir)
    rows = [r for r in ds.rows() if r["status"] == "ok"]
    if not rows:
        raise ScoreError(f"{dataset_dir}: no complete case to score")
    return ds, rows


def dataset_record(ds: Dataset, dataset_dir: str | os.PathLike, rows: list[dict],
                   suite: dict | None) -> dict:
    """The report's ``dataset``: its path, cases, complete ones, hash and suite."""
    return {"path": str(dataset_dir), "cases": len(ds), "complete": len(rows),
            "hash": ds.hash, "suite": suite}


def check_files(ds: Dataset, dataset_dir: str | os.PathLike) -> None:
    """ScoreError unless every case's files match the manifest's sha256."""
    bad = ds.verify()
    if bad:
        raise ScoreError(f"{dataset_dir}: {len(bad)} case(s) whose files do not match the "
                         f"manifest's sha256 (case {bad[0]}, {ds.row(bad[0])['file']}): run "
                         "gear-sim dataset on its spec again to rebuild them")


def data_lines(data: dict) -> list[str]:
    """The dataset scored, as the report's header gives it: two reports with the same
    hash scored the same bytes; and the suite it is, if it is one."""
    suite = data.get("suite")
    head = [f"  suite: {suite['label']} (gear-sim score --suite {suite['name']}"
            + (" --smoke" if suite["smoke"] else "") + ")"] if suite else []
    extra = [supplement_line(data["healthy_supplement"])] \
        if data.get("healthy_supplement") else []
    return head + [f"  data: {data['complete']} of {data['cases']} cases complete, dataset "
                   f"hash {data['hash'][:16]} (every file matches the manifest's sha256)"] \
        + extra


def _teeth(params: dict) -> dict:
    """The gears and the tacho of the dataset's cases, from the first case's spec row's
    ``parameters`` (every case of a spec shares the parameters file; no sensor chain:
    no tacho)."""
    geo = params["geometry"]
    tacho = params.get("sensors", {}).get("tacho")
    return {"teeth_pinion": int(geo["teeth_pinion"]), "teeth_gear": int(geo["teeth_gear"]),
            "tacho_pulses_per_rev": int(tacho["pulses_per_rev"]) if tacho else None,
            "tacho_shaft": str(tacho["shaft"]) if tacho else None,
            "bearing_orders": bearing_orders(params.get("model", {}))}


def bearing_orders(model: dict) -> list[float]:
    """The bearings' FTF, BPFO, BPFI, BSF per shaft revolution from a parameters file's
    ``model`` section."""
    from ...physics.bearings import BearingGeometry
    return list(BearingGeometry.from_section(model).order_tuple())




def _check_channels(params: dict, proto: Protocol, machine: dict) -> None:
    """The protocol's channel and angle source exist in the dataset (``params``: the
    first case's spec row's): ScoreError (one line) before any case is scored."""
    sensors = params.get("sensors")
    chain = set(sensors["housing"]["channels"]) | {"tacho"} if sensors else set()
    if proto.channel.startswith("housing_") and proto.channel not in chain:
        raise ScoreError(f"channel = {proto.channel!r} is not in the dataset: its cases "
                         + ("have the housing channels " + ", ".join(sorted(chain - {'tacho'}))
                            if chain else "have no sensor chain (give housing_* channels "
                            "in the spec's channels)"))
    if proto.angle == "tacho" and machine["tacho_pulses_per_rev"] is None:
        raise ScoreError("angle = 'tacho' is not possible: the dataset's cases have no "
                         "tacho (give tacho in the spec's channels)")


def write_report(report: dict, out: Path) -> None:
    """``scores.csv``, ``summary.json``, ``summary.md`` and the figures into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    rows = report["cases"]
    if rows:
        with open(out / "scores.csv", "w", newline="", encoding="utf-8") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    write_json(out / "summary.json", report)
    (out / "summary.md").write_text(markdown(report), encoding="utf-8")
    _plots(report, out)




def _fmt(v: Any, spec: str = ".3f") -> str:
    return "-" if v is None else format(v, spec)


def markdown(report: dict) -> str:
    """The report as Markdown: the protocol, the detectors ranked by NAB, the AUC by split."""
    data = data_lines(report["dataset"]) if "dataset" in report else []
    lines = ["# Detector scores", ""] + [f"    {t}" for t in report["protocol_text"] + data] \
        + [""]
    if "prognostics" in report:
        return "\n".join(lines + markdown_lines(report["prognostics"])) + "\n"
    det = report["detectors"]
    order = sorted(det, key=lambda n: -(det[n]["nab"]["standard"] or -1e9))
    lines += ["| rank | detector | AUC | delay median (s) | delay p90 (s) | missed | "
              "false alarms / h (95 % CI) | healthy h | NAB standard | NAB low FP | "
              "NAB low FN |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for i, n in enumerate(order, 1):
        d = det[n]
        ci = d["false_alarms_per_hour_95ci"]
        lines.append(
            f"| {i} | `{n}` | {_fmt(d['auc'])} | {_fmt(d['delay_median_s'], '.2f')} | "
            f"{_fmt(d['delay_p90_s'], '.2f')} | {d['missed']}/{d['faulty_cases']} | "
            f"{_fmt(d['false_alarms_per_hour'], '.1f')} ({_fmt(ci[0], '.1f')}-"
            f"{_fmt(ci[1], '.1f')}) | {d['healthy_hours']:.3f} | "
            f"{_fmt(d['nab']['standard'], '.1f')} | {_fmt(d['nab']['reward_low_fp'], '.1f')} | "
            f"{_fmt(d['nab']['reward_low_fn'], '.1f')} |")
    rec = report.get("dataset", {}).get("healthy_supplement")
    if rec:
        sup = {n: det[n]["supplement"] for n in order if "supplement" in det[n]}
        short = [f"`{n}` ({v['cases']} of {rec['cases']} cases)" for n, v in sup.items()
                 if v["cases"] < rec["cases"]]
        lines += ["", f"The healthy h hold the healthy supplement's windows with a verdict "
                  f"(of {rec['healthy_hours']:.3f} h: {rec['cases']} healthy cases simulated "
                  "as scored, not stored); its false alarms: "
                  + ", ".join(f"`{n}` {v['false_alarm_events']}" for n, v in sup.items())
                  + (". Scored on part of it only (see the errors): " + ", ".join(short)
                     if short else "")]
    lines += _auc_by_lines(report, order)
    if report["errors"]:
        lines += ["", "Errors:"] + [f"- {e}" for e in report["errors"]]
    return "\n".join(lines) + "\n"


def _auc_by_lines(report: dict, order: list[str]) -> list[str]:
    """The AUC of each detector by split: a table per case parameter, its groups the
    parameter's values (or quantile bins, with their edges said)."""
    det = report["detectors"]
    lines: list[str] = []
    for key in SPLITS:
        groups = list(dict.fromkeys(g for n in order for g in det[n]["auc_by"].get(key, {})))
        if not groups:
            continue
        edges = report.get("auc_by_bin_edges", {}).get(key)
        how = (f"quantile bins, edges {', '.join(f'{e:.4g}' for e in edges)}" if edges
               else "by value")
        lines += ["", f"AUC by {key} ({how}; negatives: every healthy window):", "",
                  "| detector | " + " | ".join(groups) + " |",
                  "|---|" + "---|" * len(groups)]
        for n in order:
            by = det[n]["auc_by"].get(key, {})
            lines.append(f"| `{n}` | " + " | ".join(_fmt(by.get(g)) for g in groups) + " |")
    return lines


def _plots(report: dict, out: Path) -> None:
    """``scores.png`` (ROC, delays, false alarms against threshold) and
    ``roc_by_severity.png`` (by a breakage's severity, and by a crack's depth dashed)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    det = report["detectors"]
    if not det:
        return
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.5))
    for n, d in det.items():
        axes[0].plot(d["roc"]["fpr"], d["roc"]["tpr"], label=f"{n} (AUC {_fmt(d['auc'], '.2f')})")
    axes[0].plot([0, 1], [0, 1], "k:", lw=0.8)
    axes[0].set(xlabel="false-positive rate (healthy windows)",
                ylabel="true-positive rate (faulty windows)", title="ROC, evaluation split")
    axes[0].legend(fontsize=8, loc="lower right")
    # the delay against the breakage's severity; in a dataset without a breakage, against
    # the crack's depth (one fault amount an axis, in its own unit)
    by_severity = any("breakage" in str(r.get("fault_type", "breakage")).split("+")
                      for r in report["cases"] if r.get("delay_s") is not None)
    amount, family, xlabel = (("severity", "breakage", "severity after the onset")
                              if by_severity else
                              ("crack_depth_mm", "root_crack",
                               "crack depth after the onset, mm"))
    for n in det:
        pts = [(r[amount], r["delay_s"]) for r in report["cases"]
               if r["detector"] == n and r["delay_s"] is not None
               and family in str(r.get("fault_type", "breakage")).split("+")]
        if pts:
            x, y = zip(*pts, strict=True)
            axes[1].plot(x, y, "o", ms=4, alpha=0.7, label=n)
    axes[1].set(xlabel=xlabel, ylabel="detection delay, s",
                title="delay from the first window wholly after the onset")
    axes[1].axhline(0, color="k", lw=0.6)
    if axes[1].get_legend_handles_labels()[0]:
        axes[1].legend(fontsize=8)
    for n, d in det.items():
        c = d["false_alarms_against_threshold"]
        if c["threshold"]:
            axes[2].semilogy(c["threshold"], np.maximum(c["per_hour"], 1e-3), ".-", label=n)
            if d["threshold"] is not None:
                axes[2].axvline(d["threshold"], lw=0.6, ls="--", color="k")
    axes[2].set(xlabel="threshold (score units of each detector)",
                ylabel="false-alarm events per hour (evaluation)",
                title="false alarms against threshold (dashed: calibrated)")
    if axes[2].get_legend_handles_labels()[0]:
        axes[2].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "scores.png", dpi=110)
    plt.close(fig)
    fig, axes = plt.subplots(1, len(det), figsize=(3.6 * len(det), 3.6), squeeze=False)
    for ax, (n, d) in zip(axes[0], det.items(), strict=True):
        for sev, r in d["roc_by_severity"].items():
            auc_s = d["auc_by"].get("severity", {}).get(sev)
            ax.plot(r["fpr"], r["tpr"], label=f"{float(sev):.0%} (AUC {_fmt(auc_s, '.2f')})")
        for depth, r in d.get("roc_by_crack_depth", {}).items():
            auc_s = d["auc_by"].get("crack_depth_mm", {}).get(depth)
            ax.plot(r["fpr"], r["tpr"], ls="--",
                    label=f"crack {float(depth):g} mm (AUC {_fmt(auc_s, '.2f')})")
        ax.plot([0, 1], [0, 1], "k:", lw=0.8)
        ax.set(title=n, xlabel="false-positive rate")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="lower right", title="fault amount", title_fontsize=7)
    axes[0][0].set_ylabel("true-positive rate")
    fig.tight_layout()
    fig.savefig(out / "roc_by_severity.png", dpi=110)
    plt.close(fig)
