"""Whole datasets: one task per mesh over every mesh file under a folder, on Ray or a local
process pool.

    python -m levelsets.dataset IN_DIR OUT_DIR --task sdf-grid|sample-sdf [options]
    python -m levelsets.dataset IN_DIR OUT_DIR --task sample-sdf --address ray://head:10001

or :func:`build` from Python. Every ``.obj``, ``.off``, ``.ply`` and ``.stl`` under IN_DIR gives
``OUT_DIR/<same relative path>.npz``:

- ``sdf-grid``: ``sdf`` float32 (nx, ny, nz), ``origin`` float32 (3,), ``spacing`` float32 ()
  (and ``vff`` (nx, ny, nz, 3) with ``--vff``): ``levelsets sdf``'s grid.
- ``sample-sdf``: DeepSDF's ``pos``/``neg`` (k, 4) with ``scale`` and ``offset``:
  ``levelsets sample-sdf``'s arrays.

The driver reads each mesh file and writes each result, atomically (a temporary file renamed into
place), so workers on a cluster need no shared file system, and an interrupted run leaves no
partial output. A mesh whose output exists is skipped, so a rerun resumes. A mesh that fails is
recorded in ``OUT_DIR/failures.jsonl`` (its error, size and modification time) and never stops
the others; a rerun skips it while the file is unchanged (``--retry-failed`` tries again). At the
end ``OUT_DIR/summary.json`` holds the counts and times, and is printed. Exit status: 0 when every
mesh has its output, 1 otherwise.

Executors: ``ray`` (``pip install levelsets[ray]``; a local Ray instance, or the cluster at
``--address``), ``process`` (a local process pool: the default without Ray), ``serial`` (this
process). Each task runs ``--threads-per-task`` threads (default 1): the parallelism is across
meshes.
"""

from __future__ import annotations

import argparse
import io
import json
import math
import os
import statistics
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Dict, Iterator, List, Optional, Sequence, Tuple

MESH_SUFFIXES = (".obj", ".off", ".ply", ".stl")
TASKS = ("sdf-grid", "sample-sdf")
EXECUTORS = ("auto", "ray", "process", "serial")


@dataclass
class Settings:
    """What each task computes; the defaults are the CLI's."""

    task: str = "sdf-grid"
    samples_x: int = 128
    padding: Optional[float] = None
    vff: bool = False
    sign: str = "auto"
    n: int = 250_000
    near: float = 0.95
    sigma: Tuple[float, float] = (0.05, 0.0158)
    normalize: str = "sphere"
    seed: int = 0
    closest: bool = False
    merge: bool = False
    orient: bool = False

    def check(self) -> None:
        """Refuses settings that would fail on every mesh, before any is read."""
        if self.task not in TASKS:
            raise ValueError(f"task: '{self.task}' is not one of {', '.join(TASKS)}")
        if self.samples_x < 2:
            raise ValueError(f"samples_x: must be at least 2, got {self.samples_x}")
        if self.padding is not None and not (self.padding >= 0 and math.isfinite(self.padding)):
            raise ValueError(f"padding: must be a finite non-negative length, got {self.padding}")
        if self.sign not in ("auto", "parity", "winding"):
            raise ValueError(f"sign: '{self.sign}' is not auto, parity or winding")
        if self.n < 1:
            raise ValueError(f"n: must be at least 1, got {self.n}")
        if not 0.0 <= self.near <= 1.0:
            raise ValueError(f"near: must be a fraction in [0, 1], got {self.near}")
        if len(self.sigma) != 2 or not all(math.isfinite(x) and x >= 0 for x in self.sigma):
            raise ValueError(f"sigma: two non-negative standard deviations, got {self.sigma}")
        if self.normalize not in ("sphere", "box"):
            raise ValueError(f"normalize: '{self.normalize}' is not sphere or box")


def find_meshes(in_dir: Path) -> List[Path]:
    """Every mesh file under ``in_dir``, recursively, sorted (relative paths)."""
    found = [p.relative_to(in_dir) for p in in_dir.rglob("*") if p.is_file() and p.suffix.lower() in MESH_SUFFIXES]
    return sorted(found)


def output_for(rel: Path) -> Path:
    """The output of mesh ``rel``: the same relative path with ``.npz`` for its suffix."""
    return rel.with_suffix(".npz")


def compute(data: bytes, name: str, s: Settings) -> Tuple[bytes, Dict[str, Any]]:
    """One mesh's result as the bytes of its ``.npz`` file, and facts about it."""
    import numpy as np

    from . import Mesh, sample_sdf, sdf_grid

    t0 = time.perf_counter()
    mesh = Mesh.from_bytes(data, name, merge=s.merge, orient=s.orient)
    if s.task == "sdf-grid":
        g = sdf_grid(mesh, s.samples_x, s.padding, vff=s.vff, sign=s.sign)
        arrays = {"sdf": g.values, "origin": g.origin, "spacing": np.float32(g.spacing)}
        if s.vff:
            arrays["vff"] = g.vff
        facts = {"dims": list(g.dims), "sign": g.sign}
    else:
        arrays = sample_sdf(
            mesh, s.n, s.near, tuple(s.sigma), s.normalize, s.seed, s.closest  # type: ignore[arg-type]
        )
        facts = {"pos": int(arrays["pos"].shape[0]), "neg": int(arrays["neg"].shape[0])}
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    facts.update(vertices=mesh.vertex_count, faces=mesh.face_count, compute_seconds=time.perf_counter() - t0)
    return buf.getvalue(), facts


def _task(data: bytes, name: str, settings: Dict[str, Any], threads: Optional[int] = None) -> Dict[str, Any]:
    """A worker's whole job: never raises, so one bad mesh cannot stop the run. ``threads`` sizes
    a fresh worker's thread pool (it is built at the worker's first parallel call)."""
    if threads is not None:
        _init_worker(threads)
    t0 = time.perf_counter()
    try:
        npz, facts = compute(data, name, Settings(**settings))
        return {"ok": True, "npz": npz, "facts": facts, "seconds": time.perf_counter() - t0}
    except Exception as e:  # noqa: BLE001 - every error is the mesh's record
        return {"ok": False, "error": f"{type(e).__name__}: {e}", "seconds": time.perf_counter() - t0}


def _init_worker(threads: int) -> None:
    # Before the first parallel call builds rayon's pool.
    os.environ["RAYON_NUM_THREADS"] = str(threads)


def write_atomic(path: Path, data: bytes) -> None:
    """Writes ``data`` to ``path`` through a temporary file beside it renamed into place."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _stamp(p: Path) -> Tuple[int, int]:
    st = p.stat()
    return st.st_size, st.st_mtime_ns


def _read_failures(path: Path) -> Dict[str, Dict[str, Any]]:
    out: Dict[str, Dict[str, Any]] = {}
    if path.exists():
        for line in path.read_text().splitlines():
            line = line.strip()
            if line:
                try:
                    rec = json.loads(line)
                    out[rec["mesh"]] = rec
                except (json.JSONDecodeError, KeyError):
                    continue
    return out


Job = Tuple[str, bytes]
Outcome = Tuple[str, Dict[str, Any]]


def _serial(jobs: Iterator[Job], settings: Dict[str, Any]) -> Iterator[Outcome]:
    for rel, data in jobs:
        yield rel, _task(data, rel, settings)


def _bounded(jobs: Iterator[Job], limit: int, submit: Any, wait_any: Any) -> Iterator[Outcome]:
    """Keeps at most ``limit`` tasks in flight (the driver holds only their bytes) and yields each
    mesh's result as it finishes. ``submit(rel, data)`` returns a handle; ``wait_any(handles)``
    blocks until some finish and returns their (handle, result) pairs."""
    pending: Dict[Any, str] = {}
    jobs = iter(jobs)
    exhausted = False
    while True:
        while not exhausted and len(pending) < limit:
            try:
                rel, data = next(jobs)
            except StopIteration:
                exhausted = True
                break
            pending[submit(rel, data)] = rel
        if not pending:
            return
        for handle, result in wait_any(list(pending)):
            yield pending.pop(handle), result


def _died(e: BaseException) -> Dict[str, Any]:
    """The record of a task whose worker died (killed for memory, a crash)."""
    return {"ok": False, "error": f"worker died: {type(e).__name__}: {e}", "seconds": 0.0}


def _process(jobs: Iterator[Job], settings: Dict[str, Any], workers: int, threads: int) -> Iterator[Outcome]:
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    def wait_any(futures: List[Any]) -> List[Tuple[Any, Dict[str, Any]]]:
        done, _ = wait(futures, return_when=FIRST_COMPLETED)
        out = []
        for f in done:
            try:
                out.append((f, f.result()))
            except Exception as e:  # noqa: BLE001
                out.append((f, _died(e)))
        return out

    # spawn: a fresh interpreter per worker, so each builds its own thread pool at its size.
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(workers, mp_context=ctx, initializer=_init_worker, initargs=(threads,)) as pool:
        yield from _bounded(jobs, 2 * workers, lambda rel, data: pool.submit(_task, data, rel, settings), wait_any)


def _ray(
    jobs: Iterator[Job], settings: Dict[str, Any], workers: Optional[int], threads: int, address: Optional[str]
) -> Iterator[Outcome]:
    import ray

    if not ray.is_initialized():
        # The thread count travels with each task rather than as a runtime_env, so Ray's
        # prestarted workers take the tasks (a runtime_env would start workers of its own).
        kwargs: Dict[str, Any] = dict(include_dashboard=False, logging_level="warning")
        if address:
            ray.init(address=address, **kwargs)
        else:
            ray.init(num_cpus=workers or os.cpu_count(), **kwargs)
    remote = ray.remote(num_cpus=threads, max_retries=0)(_task)

    def wait_any(refs: List[Any]) -> List[Tuple[Any, Dict[str, Any]]]:
        done, _ = ray.wait(refs, num_returns=1)
        out = []
        for ref in done:
            try:
                out.append((ref, ray.get(ref)))
            except Exception as e:  # noqa: BLE001
                out.append((ref, _died(e)))
        return out

    submit = lambda rel, data: remote.remote(data, rel, settings, threads)  # noqa: E731
    yield from _bounded(jobs, 2 * _ray_slots(threads), submit, wait_any)


def _ray_slots(threads: int) -> int:
    """Tasks Ray can run at once: the cluster's CPUs over each task's threads."""
    import ray

    return max(1, int(ray.cluster_resources().get("CPU", 1)) // max(threads, 1))


def _have_ray() -> bool:
    try:
        import ray
    except ImportError:
        return False
    # A folder named ray on the path (Ray's own /tmp/ray, say) imports as an empty namespace.
    return hasattr(ray, "init")


class _Progress:
    """tqdm's bar where tqdm is installed and stderr is a terminal, else a line a mesh."""

    def __init__(self, total: int, show: bool):
        self.total, self.show, self.count, self.bar = total, show, 0, None
        if show and sys.stderr.isatty():
            try:
                from tqdm import tqdm

                self.bar = tqdm(total=total, unit="mesh")
            except ImportError:
                pass

    def step(self, rel: str, result: Dict[str, Any]) -> None:
        self.count += 1
        if self.bar is not None:
            self.bar.update(1)
        elif self.show:
            what = "ok" if result["ok"] else f"FAILED ({result['error']})"
            print(f"[{self.count}/{self.total}] {rel}: {what}, {result['seconds']:.2f} s", file=sys.stderr)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def build(
    in_dir: "os.PathLike[str] | str",
    out_dir: "os.PathLike[str] | str",
    task: str = "sdf-grid",
    *,
    executor: str = "auto",
    address: Optional[str] = None,
    workers: Optional[int] = None,
    threads_per_task: int = 1,
    retry_failed: bool = False,
    progress: bool = True,
    **settings: Any,
) -> Dict[str, Any]:
    """Runs ``task`` on every mesh under ``in_dir`` into ``out_dir`` and returns the summary
    (also written to ``out_dir/summary.json``). ``settings`` are :class:`Settings`' fields
    (``samples_x``, ``n``, ``sigma``, …). ``executor``: ``"auto"`` (Ray when installed or an
    ``address`` is given, else a process pool), ``"ray"``, ``"process"`` or ``"serial"``."""
    t_start = time.perf_counter()
    in_dir, out_dir = Path(in_dir), Path(out_dir)
    s = Settings(task=task, **settings)
    s.check()
    if executor not in EXECUTORS:
        raise ValueError(f"executor: '{executor}' is not one of {', '.join(EXECUTORS)}")
    if not in_dir.is_dir():
        raise FileNotFoundError(f"{in_dir}: not a directory")
    if threads_per_task < 1:
        raise ValueError("threads_per_task: must be at least 1")
    if executor == "auto":
        executor = "ray" if (address or _have_ray()) else "process"
    if executor == "ray" and not _have_ray():
        raise RuntimeError("executor 'ray' needs Ray: pip install 'levelsets[ray]'")
    local_workers = workers or max(1, (os.cpu_count() or 1) // threads_per_task)

    meshes = find_meshes(in_dir)
    outputs: Dict[Path, Path] = {}
    for rel in meshes:
        o = output_for(rel)
        if o in outputs:
            raise ValueError(f"{in_dir / outputs[o]} and {in_dir / rel} would both write {out_dir / o}")
        outputs[o] = rel
    out_dir.mkdir(parents=True, exist_ok=True)
    failures_path = out_dir / "failures.jsonl"
    failures = _read_failures(failures_path)

    todo: List[Path] = []
    skipped = skipped_failed = 0
    for rel in meshes:
        if (out_dir / output_for(rel)).exists():
            skipped += 1
            continue
        rec = failures.get(str(rel))
        if rec and not retry_failed and (rec.get("size"), rec.get("mtime_ns")) == _stamp(in_dir / rel):
            skipped_failed += 1
            continue
        todo.append(rel)

    def jobs() -> Iterator[Job]:
        for rel in todo:
            yield str(rel), (in_dir / rel).read_bytes()

    cfg = asdict(s)
    if executor == "serial":
        _init_worker(threads_per_task)
        stream = _serial(jobs(), cfg)
    elif executor == "process":
        stream = _process(jobs(), cfg, local_workers, threads_per_task)
    else:
        stream = _ray(jobs(), cfg, workers, threads_per_task, address)

    bar = _Progress(len(todo), progress)
    done: List[Dict[str, Any]] = []
    failed: List[Dict[str, Any]] = []
    with open(failures_path, "a") as flog:
        for rel, r in stream:
            if r["ok"]:
                write_atomic(out_dir / output_for(Path(rel)), r["npz"])
                done.append({"mesh": rel, "seconds": r["seconds"], **r["facts"]})
                failures.pop(rel, None)
            else:
                size, mtime = _stamp(in_dir / rel)
                rec = {"mesh": rel, "error": r["error"], "size": size, "mtime_ns": mtime, "task": task}
                failures[rel] = rec
                failed.append(rec)
                flog.write(json.dumps(rec) + "\n")
                flog.flush()
            bar.step(rel, r)
    bar.close()
    # The record keeps only meshes still without an output.
    write_atomic(failures_path, "".join(json.dumps(r) + "\n" for r in failures.values()).encode())

    secs = [d["seconds"] for d in done]
    wall = time.perf_counter() - t_start
    summary: Dict[str, Any] = {
        "task": task,
        "in_dir": str(in_dir),
        "out_dir": str(out_dir),
        "executor": executor,
        "workers": _ray_slots(threads_per_task) if executor == "ray" else (1 if executor == "serial" else local_workers),
        "threads_per_task": threads_per_task,
        "meshes": len(meshes),
        "done": len(done),
        "skipped": skipped,
        "skipped_failed": skipped_failed,
        "failed": len(failed),
        "seconds": wall,
        "mesh_seconds": {
            "total": sum(secs),
            "mean": statistics.fmean(secs) if secs else 0.0,
            "median": statistics.median(secs) if secs else 0.0,
            "max": max(secs) if secs else 0.0,
        },
        "meshes_per_second": len(done) / wall if wall > 0 else 0.0,
        "failures": [{"mesh": r["mesh"], "error": r["error"]} for r in failures.values()],
        "settings": cfg,
    }
    write_atomic(out_dir / "summary.json", json.dumps(summary, indent=2).encode())
    return summary


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m levelsets.dataset",
        description="Bake SDF grids or DeepSDF samples for every mesh under IN_DIR, one task a mesh.",
    )
    p.add_argument("in_dir", type=Path, help="folder searched recursively for .obj .off .ply .stl")
    p.add_argument("out_dir", type=Path, help="where IN_DIR's relative paths get .npz files")
    p.add_argument("--task", choices=TASKS, required=True)
    p.add_argument("--executor", choices=EXECUTORS, default="auto")
    p.add_argument("--address", help="a Ray cluster, e.g. ray://head:10001 (default: a local instance)")
    p.add_argument("--workers", type=int, help="parallel tasks on this machine (default: one a core)")
    p.add_argument("--threads-per-task", type=int, default=1)
    p.add_argument("--retry-failed", action="store_true", help="try meshes recorded in failures.jsonl again")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    g = p.add_argument_group("sdf-grid")
    g.add_argument("--samples-x", type=int, default=128)
    g.add_argument("--padding", type=float)
    g.add_argument("--vff", action="store_true", help="also store the vector force field")
    g.add_argument("--sign", default="auto", choices=("auto", "parity", "winding"))
    g = p.add_argument_group("sample-sdf")
    g.add_argument("-n", type=int, default=250_000)
    g.add_argument("--near", type=float, default=0.95)
    g.add_argument("--sigma", default="0.05,0.0158", help="two noise standard deviations S1,S2")
    g.add_argument("--normalize", choices=("sphere", "box"), default="sphere")
    g.add_argument("--seed", type=int, default=0)
    g.add_argument("--closest", action="store_true")
    g = p.add_argument_group("input")
    g.add_argument("--merge", action="store_true", help="merge bit-identical vertices (STL)")
    g.add_argument("--orient", action="store_true", help="make orientations consistent")
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    a = _parser().parse_args(argv)
    try:
        sigma = tuple(float(x) for x in a.sigma.split(","))
        if len(sigma) != 2:
            raise ValueError
    except ValueError:
        print(f"error: --sigma takes two numbers S1,S2, got '{a.sigma}'", file=sys.stderr)
        return 1
    try:
        summary = build(
            a.in_dir,
            a.out_dir,
            a.task,
            executor=a.executor,
            address=a.address,
            workers=a.workers,
            threads_per_task=a.threads_per_task,
            retry_failed=a.retry_failed,
            progress=not a.quiet,
            samples_x=a.samples_x,
            padding=a.padding,
            vff=a.vff,
            sign=a.sign,
            n=a.n,
            near=a.near,
            sigma=sigma,
            normalize=a.normalize,
            seed=a.seed,
            closest=a.closest,
            merge=a.merge,
            orient=a.orient,
        )
    except (ValueError, FileNotFoundError, RuntimeError, ConnectionError) as e:
        # ConnectionError: a Ray address that does not answer (or refuses the credentials).
        print(f"error: {e}", file=sys.stderr)
        return 1
    print(json.dumps(summary, indent=2))
    return 0 if summary["meshes"] == summary["done"] + summary["skipped"] else 1


if __name__ == "__main__":
    sys.exit(main())
