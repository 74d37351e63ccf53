"""``gear-sim``: the command line of gear_sim_ros (a thin shell over the library).

Subcommands: the nodes (``pipeline``, ``simulator``, ``diagnostics``,
``recorder``, ``replay``) and the plain commands (``analyze``, ``recover``,
``info``, ``dataset``, ``study``, ``bench``). The ROS executables (``ros2 run
gear_sim_ros study``...) call the same functions; exit codes: 0 done, 2 bad
input (one line), 3 an incomplete recording (or a dataset with failed cases).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from .cli_parser import OneLineParser
from .errors import GearSimError, ParameterError
from .ros.help import NODE_COMMANDS, node_help  # plain text: loads no rclpy

if TYPE_CHECKING:                       # the commands import their modules when they run
    from .apps.score import Protocol


def _study_parser(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", metavar="DIR",
                   help="folder for the figures and tables (created; default: study_out, "
                        "with --sweeps study_out/sweeps)")
    p.add_argument("--config", metavar="FILE",
                   help="parameters file overriding the shipped config/gear_sim.yaml")
    p.add_argument("--channel", default="pinion_y",
                   help="accelerometer channel analysed in the figures (default: %(default)s; "
                        "the tables hold all six; with --sweeps, the claims' channel)")
    p.add_argument("--settle", type=float, metavar="S",
                   help="simulated seconds discarded before each record (default: 0.5; "
                        "0.2 with --sweeps --quick)")
    p.add_argument("--sweeps", action="store_true",
                   help="instead of the paper's 3 x 3: sweep severity (10 %% steps, every "
                        "breakage shape), bearing stiffness, load, viscosity and speed for "
                        "the three friction models, and map where each claim of the paper "
                        "holds (claim_map.csv/.png/.md, sweep_cases.csv, sweeps.json, "
                        "convergence.csv, figures; docs: the paper's study, sweeps)")
    p.add_argument("--workers", type=int, metavar="N",
                   help="with --sweeps: worker processes of the local Dask cluster "
                        "(default: the core count; 0: in this process, without Dask)")
    p.add_argument("--quick", action="store_true",
                   help="with --sweeps: fewer steps and values, shorter records (a smoke "
                        "test; its numbers are not the full sweeps')")


def _bench_parser(p: argparse.ArgumentParser) -> None:
    p.add_argument("what", nargs="?", default="integrator",
                   choices=("integrator", "node", "diagnostics", "recording", "overload", "dataset",
                            "view", "bearing", "all"),
                   help="what to benchmark (default: %(default)s)")
    p.add_argument("--config", metavar="FILE", help="parameters file")
    p.add_argument("--seconds", type=float, default=10.0, metavar="S",
                   help="simulated seconds timed for our integrator (default: %(default)s)")
    p.add_argument("--scipy-seconds", type=float, default=0.01, metavar="S",
                   help="simulated seconds timed for solve_ivp (default: %(default)s)")
    p.add_argument("--quick", action="store_true",
                   help="short runs, for a smoke test (figures are less precise)")


def _dataset_parser(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", help="dataset spec (YAML: grid and/or random design, scenario, "
                   "duration, channels, formats; docs: datasets)")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="dataset folder (created; a re-run resumes it; with --scheduler, a "
                        "path every worker can write)")
    p.add_argument("--workers", type=int, metavar="N",
                   help="worker processes of the local Dask cluster (default: the core "
                        "count; 0: in this process, without Dask)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="an existing Dask cluster, e.g. tcp://HOST:8786, instead of a local one")
    p.add_argument("--dry-run", action="store_true",
                   help="validate the spec, say what would run and the disk space needed, "
                        "write nothing")


#: gear-sim score --live: the default replay rate
LIVE_RATE = 50.0
#: the scoring protocol's fields (apps.score.Protocol) and the options that set them
PROTOCOL_OPTIONS = {"window_s": "--window-s", "hop_s": "--hop-s", "channel": "--channel",
                    "angle": "--angle", "false_alarms_per_hour": "--false-alarms-per-hour",
                    "calibration_fraction": "--calibration-fraction",
                    "nab_window_s": "--nab-window-s"}


def _score_parser(p: argparse.ArgumentParser) -> None:
    from .apps.score import ANGLE_SOURCES, BASELINES, Protocol
    from .apps.suites import names
    d = Protocol()
    p.add_argument("dataset", nargs="?", help="dataset folder (gear-sim dataset); with "
                   "--suite, where the suite's data are built or reused (default: "
                   "suites/NAME-vVERSION)")
    p.add_argument("--suite", metavar="NAME", help="a shipped benchmark suite "
                   f"(config/benchmarks/NAME.yaml: {', '.join(names())}): build its "
                   "dataset (or resume and verify it) and score it with the suite's protocol "
                   "(docs: benchmark suites)")
    p.add_argument("--smoke", action="store_true", help="with --suite: its small subset "
                   "(fewer, shorter cases), as the tests run it")
    p.add_argument("--no-healthy-supplement", action="store_true",
                   help="with --suite: skip its healthy supplement (healthy cases simulated "
                        "and scored as they run, for the false alarms); faster, but the "
                        "false alarms are then the stored evaluation split's only and do "
                        "not compare with the leaderboard's")
    p.add_argument("--detector", action="append", default=[], metavar="NAME",
                   help="module:function or module:Class (importable here and on every "
                        "worker; a class with snapshot(operating_h) is a unit prognoser, "
                        "for a degradation history), repeatable; default: the baselines "
                        + ", ".join(BASELINES) + ", and on a history the unit prognoser "
                        "tsa_change")
    p.add_argument("--live", metavar="CMD",
                   help="a ROS 2 detector node command, started afresh per case, the case "
                        "replayed into it (docs: scoring a detector); scored alone (on a "
                        "suite, without its healthy supplement)")
    p.add_argument("--out", default="score_out", metavar="DIR",
                   help="report folder (default: %(default)s)")
    # the protocol's options default to None, so that --suite refuses any one given
    p.add_argument("--channel", help="channel of the baselines: a body's, or a housing_* "
                   f"channel of the dataset's sensor chain (default: {d.channel})")
    p.add_argument("--angle", choices=ANGLE_SOURCES,
                   help="the baselines' shaft angle: exact (the model's) or tacho (estimated "
                        "from the tacho channel, as a test rig does; detectors then get no "
                        f"exact angle) (default: {d.angle})")
    p.add_argument("--window-s", type=float, metavar="S", help="window given to offline "
                   f"detectors, s (default: {d.window_s:g}, the diagnostics node's)")
    p.add_argument("--hop-s", type=float, metavar="S",
                   help=f"hop between windows, s (default: {d.hop_s:g})")
    p.add_argument("--false-alarms-per-hour", type=float, metavar="R", help="calibration "
                   f"target of the thresholds (default: {d.false_alarms_per_hour:g})")
    p.add_argument("--calibration-fraction", type=float, metavar="F", help="share of the "
                   "cases (with and without a fault alike; on a degradation history, of the "
                   f"units) held out for calibration (default: {d.calibration_fraction:g})")
    p.add_argument("--nab-window-s", type=float, metavar="S",
                   help=f"NAB window from each onset, s (default: {d.nab_window_s:g})")
    p.add_argument("--workers", type=int, metavar="N",
                   help="local Dask workers (default: the core count; 0: in this process)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask cluster")
    p.add_argument("--rate", type=float, metavar="R",
                   help="with --live: replay rate, held back by the detector (default: "
                        f"{LIVE_RATE:g})")


def _analyze_parser(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", help="MCAP recording (from the recorder or the pipeline)")
    p.add_argument("--out", default="analysis_out", metavar="DIR",
                   help="folder for the plots and tables (default: %(default)s)")
    p.add_argument("--channel", default="pinion_y", help="channel of the spectrum, spectrogram "
                   "and trend plots: a body's, or a housing_* channel the recording holds "
                   "(default: %(default)s; the CSV holds all)")
    p.add_argument("--window-s", type=float, default=1.0, metavar="S",
                   help="window length, s; 0: automatic, whole turns of both shafts "
                        "(default: %(default)s; the diagnostics node's window_s)")
    p.add_argument("--hop-s", type=float, default=0.5, metavar="S",
                   help="time between windows, s (default: %(default)s; the node's hop_s)")


def _recover_parser(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", help="a recording cut short (e.g. the recorder was killed)")
    p.add_argument("output", help="new MCAP file to write")
    p.add_argument("--overwrite", action="store_true", help="replace OUTPUT if it exists")


def _info_parser(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", help="MCAP recording")


@contextlib.contextmanager
def _option_names(**options: str) -> Iterator[None]:
    """Library errors name the function's arguments (window_s); the user typed
    options (--window-s): re-raise under the option's name."""
    try:
        yield
    except ParameterError as e:
        if e.name not in options:
            raise
        raise ParameterError(options[e.name], e.value, e.allowed) from None


@contextlib.contextmanager
def _output_folder(out: str) -> Iterator[None]:
    """Refuse an ``--out`` that cannot become a folder, before any work; if the
    command then fails, remove the folders it created, so an error leaves
    nothing behind (a folder that existed before is left as it is)."""
    p = Path(out)
    if p.exists() and not p.is_dir():
        raise ParameterError("--out", out, "a folder is needed, and this is an existing file")
    created, base = None, p
    while not base.exists() and not base.is_symlink():
        created, base = base, base.parent
    if not base.is_dir():
        raise ParameterError("--out", out, f"{base} is a file, not a folder")
    writable(base, "--out", out)
    try:
        yield
    except BaseException as e:
        if created is not None:
            import shutil
            shutil.rmtree(created, ignore_errors=True)
        # os.access cannot foresee everything (root in /proc, a full disk)
        if isinstance(e, OSError) and e.filename and _inside(e.filename, created or p):
            raise ParameterError("--out", out, f"cannot write {e.filename} "
                                 f"({e.strerror or type(e).__name__})") from None
        raise


def writable(folder: Path, option: str, value: str) -> None:
    """Refuse a folder this process cannot create files in, by creating (and removing)
    one: ``os.access`` says yes to root for a read-only filesystem or ``/proc``."""
    import tempfile
    try:
        with tempfile.TemporaryFile(dir=folder, prefix=".gear_sim_probe_"):
            pass
    except OSError as e:
        raise ParameterError(option, value, f"cannot create files in {folder} "
                             f"({e.strerror or type(e).__name__})") from None


def _inside(name: str | os.PathLike[str], folder: Path) -> bool:
    f, n = folder.resolve(), Path(name).resolve()
    return n == f or f in n.parents


def _run_analyze(args: argparse.Namespace) -> int:
    from .apps.reports.analyze import analyze_recording
    with _output_folder(args.out), _option_names(window_s="--window-s", hop_s="--hop-s",
                                                  channel="--channel"):
        s = analyze_recording(args.file, args.out, args.channel, args.window_s, args.hop_s,
                              progress=lambda m: print(m, file=sys.stderr, flush=True))
    print(f"{s['blocks']} blocks ({s['samples'] / s['sample_rate_hz']:.1f} s), "
          f"{s['windows']} windows, {len(s['gaps'])} gap(s), {s['missing_samples']} samples "
          f"missing -> {args.out}/: " + ", ".join(s["files"]))
    return 0


def _run_recover(args: argparse.Namespace) -> int:
    from .recording.reader import recover
    r = recover(args.file, args.output, overwrite=args.overwrite)
    total = sum(r["counts"].values())
    print(f"recovered {total} messages into {r['output']} ({r['source_end']}): "
          + ", ".join(f"{t} {n}" for t, n in sorted(r["counts"].items())))
    return 0


def _run_info(args: argparse.Namespace) -> int:
    from .recording.reader import topics
    found = topics(args.file)
    if not found:
        print(f"{args.file}: no topics (a valid recording with nothing in it)")
    for t in sorted(found.values(), key=lambda t: t.topic):
        print(f"{t.topic:<32} {t.type_name:<40} {t.count:>9} messages")
    return 0


def _run_study(args: argparse.Namespace) -> int:
    from .config import load_config
    if not args.sweeps and (args.workers is not None or args.quick):
        raise ParameterError("--workers" if args.workers is not None else "--quick",
                             args.workers if args.workers is not None else True,
                             "only with --sweeps")
    if args.workers is not None and args.workers < 0:
        raise ParameterError("--workers", args.workers, "must be >= 0 (0: in this process)")
    out = args.out or ("study_out/sweeps" if args.sweeps else "study_out")
    cfg = load_config(args.config)
    t0 = time.perf_counter()
    say = lambda m: print(m, file=sys.stderr, flush=True)  # noqa: E731
    if args.sweeps:
        from .apps.reports.sweeps import print_summary, run_sweeps
        with _output_folder(out), _option_names(channel="--channel", settle_s="--settle",
                                                workers="--workers"):
            summary = run_sweeps(out, cfg, quick=args.quick, workers=args.workers,
                                 channel=args.channel, settle_s=args.settle, progress=say)
        run = summary["run"]
        print(f"sweeps written to {out}/ in {time.perf_counter() - t0:.1f} s ({run['cases']} "
              f"cases on {run['engine']}, {run['startup_s']:.1f} s of it start-up): "
              + ", ".join(summary["files"]))
        print_summary(summary, print)
        if summary["failed"]:
            say(f"gear-sim: {len(summary['failed'])} case(s) failed (listed above); their "
                "cells of the claim map say so")
            return 3
        return 0
    from .apps.reports.study import run_study
    with _output_folder(out), _option_names(channel="--channel", settle_s="--settle"):
        summary = run_study(out, cfg, channel=args.channel,
                            settle_s=0.5 if args.settle is None else args.settle,
                            progress=say)
    print(f"study written to {out}/ in {time.perf_counter() - t0:.1f} s: "
          + ", ".join(summary["files"]))
    print("the paper's conclusions, checked on our model (details in conclusions.json):")
    for c in summary["conclusions"].values():
        verdict = "holds" if c["holds"] else "NOT held"
        per = c.get("per_model_per_harmonic")
        if per and not c["holds"]:
            where = [h + 1 for h in range(3) if all(v[h] for v in per.values())]
            if where:
                verdict = "partly: harmonic " + ", ".join(map(str, where))
        print(f"  {verdict:<22} {c['claim']}")
    return 0


def _run_score(args: argparse.Namespace) -> int:
    from .apps.reports.score import run_scoring
    from .apps.score import Protocol
    from .errors import check_range
    if args.rate is not None and not args.live:
        raise ParameterError("--rate", args.rate, "only with --live (the replay rate of a "
                             "live detector)")
    if args.live:
        args.rate = check_range("--rate", LIVE_RATE if args.rate is None else args.rate,
                                0.0, 1000.0, low_open=True)
    if args.live and args.angle not in (None, "exact"):
        raise ParameterError("--angle", args.angle, "exact with --live (a live detector "
                             "node gets the stream as it is; the tacho is on it)")
    if args.live and (args.detector or args.workers is not None or args.scheduler):
        raise ParameterError("--live", args.live, "scored alone: without --detector, "
                             "--workers and --scheduler")
    _workers_or_scheduler(args)
    proto = Protocol(**{f: getattr(args, f) for f in PROTOCOL_OPTIONS
                        if getattr(args, f) is not None})
    with _option_names(**PROTOCOL_OPTIONS):
        proto.check()
    say = lambda m: print(m, file=sys.stderr, flush=True)  # noqa: E731
    suite, healthy = None, list[dict]()
    if args.suite:
        built = _build_suite(args)
        if built is None:
            return 3
        suite, proto, healthy = built
    elif args.smoke:
        raise ParameterError("--smoke", True, "only with --suite NAME")
    elif args.dataset is None:
        raise ParameterError("dataset", None, "a dataset folder is needed (or --suite NAME)")
    if args.no_healthy_supplement and not args.suite:
        raise ParameterError("--no-healthy-supplement", True, "only with --suite NAME")
    with _output_folder(args.out):
        if args.live:
            from .ros.score_live import run_live
            report = run_live(args.dataset, args.live, args.out, proto, rate=args.rate, say=say,
                              suite=suite, verified=suite is not None)
        else:
            report = run_scoring(args.dataset, args.detector or None, args.out,
                                 proto, workers=args.workers, scheduler=args.scheduler, say=say,
                                 suite=suite, verified=suite is not None,
                                 healthy=healthy)
    from .apps.reports.score import markdown
    print(markdown(report))
    for e in report["errors"]:
        print(f"gear-sim: {e}", file=sys.stderr)
    written = [f for f in ("scores.csv", "summary.json", "summary.md", "scores.png",
                           "roc_by_severity.png") if (Path(args.out) / f).exists()]
    print(f"report -> {args.out}/: " + ", ".join(written))
    return 3 if report["errors"] else 0


def _build_suite(args: argparse.Namespace) -> tuple[dict, Protocol, list] | None:
    """``gear-sim score --suite NAME``: the suite's dataset built (or resumed and
    verified) into ``args.dataset`` (set to its default when not given); returns (the
    suite's label, version and name as the report names them, its protocol, the spec
    rows of its healthy supplement), or None when cases failed (listed above, as
    ``gear-sim dataset`` lists them)."""
    from .apps.suites import load_suite, planned
    from .dataset import plan_dataset, run_plan
    fixed = [f for f in PROTOCOL_OPTIONS if getattr(args, f) is not None]
    if fixed:
        raise ParameterError(PROTOCOL_OPTIONS[fixed[0]], getattr(args, fixed[0]),
                             "a suite fixes its scoring protocol (suite.protocol in its file, "
                             "so that every score of it compares): drop the option")
    suite = load_suite(args.suite, smoke=args.smoke)
    args.dataset = args.dataset or str(Path("suites") / suite.label)
    print(f"suite {suite.label}: {suite.description}", file=sys.stderr, flush=True)
    spec, healthy, size = planned(suite, not (args.no_healthy_supplement or args.live))
    print(size, file=sys.stderr, flush=True)
    with _output_folder(args.dataset):
        plan = plan_dataset(spec, args.dataset)
    if plan.superseded:       # a dataset run would remove them: not for a named suite
        raise ParameterError("dataset", args.dataset, f"holds {len(plan.superseded)} case "
                             f"file(s) that are not suite {suite.label}'s (another suite's "
                             "or version's): give its own folder or a new one; nothing "
                             "was removed")
    print(plan.describe(), file=sys.stderr, flush=True)
    s = run_plan(plan, workers=args.workers, scheduler=args.scheduler, progress=True)
    print(f"suite {suite.label}: " + s.line(args.dataset), file=sys.stderr,
          flush=True)
    if s.failed:
        print(f"gear-sim: {len(s.failed)} case(s) of the suite failed (listed above); run the "
              "same command again to retry them", file=sys.stderr)
        return None
    return {"name": suite.name, "version": suite.version, "smoke": suite.smoke,
            "label": suite.label}, suite.protocol, healthy


def _workers_or_scheduler(args: argparse.Namespace) -> None:
    """--workers N or --scheduler ADDRESS, checked before anything runs (a scheduler
    that does not answer is one line at once, not a plan and a timeout)."""
    if args.scheduler and args.workers is not None:
        raise ParameterError("--workers", args.workers, "give --workers (a local cluster) or "
                             "--scheduler (an existing one), not both")
    if args.workers is not None and args.workers < 0:
        raise ParameterError("--workers", args.workers, "must be >= 0 (0: in this process)")
    if args.scheduler:
        from .apps.engine import check_scheduler
        check_scheduler(args.scheduler)


def _run_dataset(args: argparse.Namespace) -> int:
    from .dataset import plan_dataset, run_plan
    _workers_or_scheduler(args)
    with _output_folder(args.out):        # checks only: the plan writes nothing
        plan = plan_dataset(args.spec, args.out)
    print(plan.describe(), file=sys.stderr, flush=True)
    if args.dry_run:
        return 0
    s = run_plan(plan, workers=args.workers, scheduler=args.scheduler, progress=True)
    print(s.line(args.out))
    if s.failed:
        print(f"gear-sim: {len(s.failed)} case(s) failed (listed above); run the same command "
              "again to retry them", file=sys.stderr)
        return 3
    return 0


def _run_bench(args: argparse.Namespace) -> int:
    from .errors import check_range
    check_range("--seconds", args.seconds, 0.01, 3600.0)
    check_range("--scipy-seconds", args.scipy_seconds, 0.001, 60.0)
    if args.config is not None:
        from .config import load_config
        load_config(args.config)          # a bad file is one line before any benchmark
    from .apps import bench
    if args.what in ("integrator", "all"):
        bench.run_benchmark(config=args.config, seconds=args.seconds,
                            scipy_seconds=args.scipy_seconds, quick=args.quick)
    if args.what in ("diagnostics", "all"):
        bench.run_diagnostics_benchmark()
    if args.what in ("node", "all"):
        bench.run_node_benchmark(seconds=5.0 if args.quick else 20.0)
        from .apps.bench_sensors import run_pipeline_sensor_cost
        run_pipeline_sensor_cost(seconds=5.0 if args.quick else 20.0,
                                 rounds=1 if args.quick else 5)
    if args.what in ("recording", "all"):
        bench.run_recording_benchmark(seconds=30.0 if args.quick else 600.0)
    if args.what in ("overload", "all"):
        bench.run_overload_benchmark(seconds=10.0 if args.quick else 30.0)
    if args.what in ("dataset", "all"):
        from .apps.bench_dataset import run_dataset_benchmark
        run_dataset_benchmark(quick=args.quick)
    if args.what in ("bearing", "all"):
        from .apps.bench_bearing import run_bearing_cost
        run_bearing_cost(quick=args.quick)
    if args.what in ("view", "all"):
        import importlib.util
        missing = [m for m in ("foxglove", "websockets") if importlib.util.find_spec(m) is None]
        if missing:
            print(f"live view benchmark skipped: it needs {' and '.join(missing)} (pip "
                  "install 'gear_sim_ros[view]')")
        else:
            from .apps.bench_view import run_view_cost
            run_view_cost(seconds=5.0 if args.quick else 20.0, rounds=1 if args.quick else 5)
    return 0


COMMANDS = {
    "analyze": ("analyse a recording offline: indicators CSV, spectrum, spectrogram, trends",
                _analyze_parser, _run_analyze),
    "recover": ("rebuild a valid MCAP file from a recording cut short by a hard kill",
                _recover_parser, _run_recover),
    "info": ("list the topics of a recording", _info_parser, _run_info),
    "dataset": ("a labelled dataset: one MCAP per case of a YAML spec (grid, random design, "
                "fault onsets, degradation histories), a manifest, on a local or an existing "
                "Dask cluster; resumable",
                _dataset_parser, _run_dataset),
    "score": ("score detectors against a dataset's ground truth (baselines, module:function, "
              "module:Class, or a live ROS node): delay, false alarms, AUC, NAB; on a "
              "degradation history, the remaining useful life of detectors and unit "
              "prognosers (RMSE, PHM 2008 score, alpha-lambda)",
              _score_parser, _run_score),
    "study": ("run the paper's study (friction x breakage) and write Figures 1, 2, 4, 5, 6",
              _study_parser, _run_study),
    "bench": ("benchmarks: integrator against scipy's solve_ivp with convergence figures; "
              "diagnostics cost per window; simulator node CPU share at real time; "
              "ten minutes of recording (blocks lost, drift); the pipeline overloaded "
              "(1 x beside two busy processes, 3 x, 10 x, as fast as possible); dataset "
              "throughput on 1 and 2 Dask workers against a plain loop",
              _bench_parser, _run_bench),
}


#: the signal that stopped a plain command (SIGTERM is raised as KeyboardInterrupt, so
#: that both stop the same way: outputs of a run not done are removed, a dataset's
#: finished cases and manifest are kept)
_STOPPED_BY: dict[str, int] = {"signal": 0}


def _on_sigterm(signum: int, _frame: object) -> None:
    if not _STOPPED_BY["signal"]:
        _STOPPED_BY["signal"] = signum
        raise KeyboardInterrupt


def _guard(fn: Callable[[argparse.Namespace], int], args: argparse.Namespace) -> int:
    """Run a plain command: exit 0 done, 2 bad input (one line), 3 an incomplete
    result (the command's own), 128 + the signal's number when Ctrl-C (130) or
    SIGTERM (143) stopped it (docs: the exit codes)."""
    import signal
    signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        return fn(args)
    except GearSimError as e:
        print(f"gear-sim: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        # a file the library did not expect to fail (unreadable, disk full)
        where = f"{e.filename}: " if e.filename else ""
        print(f"gear-sim: error: {where}{e.strerror or e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        sig = _STOPPED_BY["signal"] or signal.SIGINT
        print(f"gear-sim: interrupted ({signal.Signals(sig).name})", file=sys.stderr)
        return 128 + int(sig)


def split_ros_args(args: list) -> tuple[list, list]:
    """``(own, ros)``: the arguments before ``--ros-args``, and it with what follows."""
    if "--ros-args" in args:
        i = args.index("--ros-args")
        return args[:i], args[i:]
    return list(args), []


def _run_node(name: str, rest: list) -> int:
    import importlib

    from .ros.help import PARSERS
    if name in PARSERS and (rest[:1] in (["-h"], ["--help"]) or (name == "replay" and not rest)):
        PARSERS[name]().parse_args(rest[:1])      # --help, or the missing file's one line
        return 0
    if rest[:1] in (["-h"], ["--help"]):
        print(node_help(name))
        return 0
    from . import stopping
    stopping.install()      # before rclpy and numba load: Ctrl-C at start-up stops quietly
    module = importlib.import_module(NODE_COMMANDS[name][1])
    return module.main([f"gear-sim {name}"] + rest)


def main(argv: Sequence[str] | None = None) -> int:
    import signal
    if hasattr(signal, "SIGPIPE"):
        signal.signal(signal.SIGPIPE, signal.SIG_DFL)   # `gear-sim ... | head` ends quietly
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in NODE_COMMANDS:
        return _run_node(argv[0], argv[1:])
    parser = OneLineParser(
        prog="gear-sim",
        description="Virtual helical gearbox with tooth breakage and friction "
                    "(10-DOF model of 'Frictional Effects on the Diagnostics of Helical "
                    "Gear Tooth Defects').")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (help_, _module) in NODE_COMMANDS.items():
        sub.add_parser(name, help=f"{help_} (gear-sim {name} --help)", add_help=False)
    for name, (help_, build, _) in COMMANDS.items():
        build(sub.add_parser(name, help=help_, description=help_))
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    return _guard(COMMANDS[args.command][2], args)


def _single(name: str) -> Callable[..., int]:
    def entry(argv: Sequence[str] | None = None) -> int:
        help_, build, run = COMMANDS[name]
        parser = OneLineParser(prog=name, description=help_)
        build(parser)
        # ROS passes --ros-args ... to every executable; they mean nothing here
        own, _ros = split_ros_args(list(sys.argv[1:] if argv is None else argv))
        return _guard(run, parser.parse_args(own))
    return entry


study_main = _single("study")
analyze_main = _single("analyze")
recover_main = _single("recover")
info_main = _single("info")
dataset_main = _single("dataset")
score_main = _single("score")
bench_main = _single("bench")

if __name__ == "__main__":
    sys.exit(main())
