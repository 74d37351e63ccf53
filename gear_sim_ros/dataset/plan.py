"""A run's plan: what is left to do of a spec in a folder (resume), the disk space it
needs, and the folder's lock (no rclpy)."""

from __future__ import annotations

import os
import shutil
import socket
from dataclasses import dataclass, field
from pathlib import Path

from .case import CHUNK_SAMPLES
from .errors import DatasetError
from .rows import TRUTH_COLUMNS, VIBRATION_COLUMNS, file_names, row_hash
from .spec import DatasetSpec, load_spec
from .store import read_known, verified

LOCK = ".lock"


def free_bytes(path: str | os.PathLike) -> int:
    """Free bytes on the filesystem of ``path`` (or of its nearest existing parent)."""
    p = Path(path).absolute()
    while not p.exists():
        p = p.parent
    return shutil.disk_usage(p).free


def estimate_bytes(row: dict) -> int:
    """An upper bound of a case's files: the data uncompressed, and the messages'
    own bytes (zstd usually saves a little on the accelerations, more on the angles)."""
    n = int(row["samples"])
    blocks = -(-n // int(row["block_size"]))
    mcap = n * 4 * (len(VIBRATION_COLUMNS) + len(TRUTH_COLUMNS)) + blocks * 2 * 400 \
        + (n // CHUNK_SAMPLES + 2) * 100 + len(row["changes"]) * 600 + 64 * 1024
    cols = n * 4 * len(row["channels"]) + 4096
    return mcap + cols * (len(row["formats"]) - 1)


@dataclass
class Plan:
    """What a run will do: rows to run, rows complete from an earlier run, bytes needed."""

    spec: DatasetSpec
    out: Path
    todo: list                   # indices into spec.rows
    complete: dict               # index -> result of the earlier run (verified)
    need_bytes: int
    free_bytes: int
    superseded: list = field(default_factory=list)   # files of cases no longer in the spec
    stale_parts: list = field(default_factory=list)

    def describe(self) -> str:
        n = len(self.spec.rows)
        sim = sum(self.spec.rows[i]["duration_s"] for i in self.todo)
        return (f"{n} case(s) in {self.spec.source}: {len(self.complete)} complete from an "
                f"earlier run, {len(self.todo)} to run ({sim:g} s simulated, about "
                f"{size_text(self.need_bytes)} on disk; {size_text(self.free_bytes)} free in "
                f"{self.out})")


def size_text(n: float) -> str:
    """Bytes in words (``12.3 MB``)."""
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if abs(n) < 1000 or unit == "TB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000.0
    return f"{n:.1f} TB"


def plan_dataset(spec: DatasetSpec | str | os.PathLike, out: str | os.PathLike) -> Plan:
    """Validate everything and find what is left to do; changes nothing on disk.

    ``spec``: a spec file or a :class:`DatasetSpec`. DatasetError if the output
    cannot be a dataset folder or the disk lacks the space the cases to run need."""
    spec = spec if isinstance(spec, DatasetSpec) else load_spec(spec)
    try:
        import pyarrow  # noqa: F401  (the manifest)
    except ImportError:
        raise DatasetError("gear-sim dataset needs pyarrow (and Dask for more than one "
                           "process): pip install 'gear_sim_ros[dataset]'") from None
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise DatasetError(f"--out {out}: an existing file; a folder is needed")
    if out.is_dir():
        FolderLock(out).refuse_if_held()         # before any plan is printed
    complete, todo = {}, []
    hashes = [row_hash(r) for r in spec.rows]
    known = read_known(out) if out.is_dir() else {}
    for i, (row, h) in enumerate(zip(spec.rows, hashes, strict=True)):
        if h in known and verified(out, row, h, known[h]):
            complete[i] = known[h]
        else:
            todo.append(i)
    stale, superseded = [], []
    if out.is_dir():
        stale = sorted(p for p in out.iterdir() if p.name.startswith("case-")
                       and p.name.endswith(".part"))
        wanted = {n for r in spec.rows for n in file_names(r).values()}
        superseded = sorted(p for p in out.iterdir() if p.name.startswith("case-")
                            and p.suffix in (".mcap", ".npz", ".parquet")
                            and p.name not in wanted)
    need = sum(estimate_bytes(spec.rows[i]) for i in todo) + 1_000_000 + 1000 * len(spec.rows)
    # what this run removes or overwrites frees space first
    reclaim = sum(p.stat().st_size for p in stale + superseded if p.exists())
    for i in todo:
        for n in file_names(spec.rows[i]).values():
            if (out / n).is_file():
                reclaim += (out / n).stat().st_size
    free = free_bytes(out)
    if need > free + reclaim:
        raise DatasetError(f"--out {out}: not enough disk space: the {len(todo)} case(s) to "
                           f"run need up to {size_text(need)}, the filesystem has "
                           f"{size_text(free)} free" + (f" (+{size_text(reclaim)} this run "
                                                        "would free)" if reclaim else ""))
    return Plan(spec, out, todo, complete, need, free, superseded, stale)


class FolderLock:
    """``DIR/.lock`` while a run writes there: a second run on the same folder is
    refused (its clean-up would delete the first one's temporary files)."""

    def __init__(self, out: Path) -> None:
        self.path = out / LOCK
        self.fd: int | None = None

    def __enter__(self) -> FolderLock:
        me = f"{socket.gethostname()} {os.getpid()}"
        for _ in range(2):
            try:
                self.fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
                os.write(self.fd, me.encode())
                return self
            except FileExistsError:
                self.refuse_if_held()
                self.path.unlink(missing_ok=True)        # left by a killed run
        raise DatasetError(f"{self.path}: cannot take the folder's lock")

    def refuse_if_held(self) -> None:
        """DatasetError if a live run holds the folder (a lock of a dead one is stale)."""
        try:
            host, pid = self.path.read_text().split()
        except FileNotFoundError:
            return
        except (OSError, ValueError):
            host, pid = "", "0"
        if host == socket.gethostname() and _alive(int(pid)):
            raise DatasetError(f"{self.path.parent}: another gear-sim dataset run "
                               f"(pid {pid}) is writing to this folder") from None
        if host and host != socket.gethostname():
            raise DatasetError(f"{self.path.parent}: a run on {host} (pid {pid}) "
                               f"holds {self.path}; remove it if that run is over") from None

    def __exit__(self, *exc: object) -> None:
        if self.fd is not None:
            os.close(self.fd)
            self.path.unlink(missing_ok=True)


def _alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
