"""Running a sweep on Dask distributed, and the same points serially.

``run_sweep`` opens the output directory (``store.py``: resume), submits one
task per pending point and writes each row as its task finishes. By default
it starts an embedded ``LocalCluster`` on loopback with one single-threaded
worker process per core (``n_workers = os.cpu_count()``,
``threads_per_worker = 1``, ``processes = True``: IPOPT holds the GIL-free
part of a solve, but the post-processing is Python, so processes, not
threads). With ``scheduler=ADDRESS`` it submits to an existing cluster
instead, whose workers must be able to import this package (checked first).

The points go in ``SweepDefinition.submission_order`` (layout and geometry
outermost, then a boustrophedon over the other fields) and are handed out
in contiguous blocks, one per worker, with stealing (``blocks.py``): each
task is pinned (loosely) to the worker whose block it belongs to, with one
task queued behind each running one. So a worker solves neighbours of the
grid one after the other and re-solves warm from one step away, and builds
a problem for few geometries (``worker.py``: a per-process cache). Each
point is its own task, not a chunk, so that every row is written, and
counted, when its point finishes: a killed sweep loses only the points
being solved.

Dask is imported only here, inside the functions: the rest of the package
works without the ``sweep`` extra.
"""

from __future__ import annotations

import logging
import math
import os
import signal
import statistics
import sys
import threading
import time
import uuid
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

from .. import __version__
from ..util.checks import check_integer
from .blocks import BlockDispatcher
from .plots import write_figures
from .points import SweepDefinition, SweepPoint
from .progress import SweepProgress
from .store import RETRIED_STATUS, SweepStore
from .worker import solve_point

__all__ = ["run_sweep", "solve_serial", "SweepOutcome", "require_dask", "INSTALL_HINT"]

INSTALL_HINT = "sweeps run on Dask, which is not installed: pip install 'twr-opt[sweep]'"
_CONNECT_TIMEOUT = 20.0  # s, to reach a scheduler
_WORKER_TIMEOUT = 60.0  # s, for a scheduler to have a worker
_POLL = 2.0  # s, between looks at the workers the cluster has
_DEPTH = 1  # tasks queued on a worker behind each running one (more measured no faster)
_FOREIGN_MIN = 8  # points, to steal for a problem not built yet, before any cost is measured


def require_dask() -> None:
    """ValueError with ``INSTALL_HINT`` when ``dask.distributed`` cannot be imported."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise ValueError(INSTALL_HINT) from None


def _stderr(message: str) -> None:
    print(f"twr-opt sweep: {message}", file=sys.stderr, flush=True)


@dataclass(frozen=True)
class SweepOutcome:
    """What a run of a sweep did.

    ``rows`` are every point's row in grid order (this run's and earlier
    runs'); ``solved`` the number solved by this run, in ``elapsed`` s of
    which ``startup`` went to starting or reaching the cluster.
    """

    out_dir: Path
    rows: list[dict]
    counts: dict
    solved: int
    resumed: int
    elapsed: float
    startup: float
    figures: list[str] = field(default_factory=list)

    @property
    def rate(self) -> float:
        """Points per second of this run, the cluster start-up excluded."""
        busy = self.elapsed - self.startup
        return self.solved / busy if self.solved and busy > 0 else float("nan")


def _worker_version() -> str:
    import twr_opt

    return twr_opt.__version__


@contextmanager
def _workers_ignore_sigint():
    """SIGINT ignored while the embedded cluster starts its worker processes, which keep that
    (Python installs no KeyboardInterrupt in a process started so): a terminal's Ctrl-C, sent to
    the whole process group, then stops this process alone, which closes them (each printed a
    KeyboardInterrupt traceback). A Ctrl-C in the second or two of the start is lost."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


class _Cluster:
    """A Dask client on an embedded LocalCluster or an existing scheduler."""

    def __init__(self, scheduler: str | None, workers: int | None):
        import dask
        from distributed import Client, LocalCluster

        self.cluster = None
        if scheduler is None:
            n = (os.cpu_count() or 1) if workers is None else workers
            # Loopback only; no dashboard, and the scheduler's HTTP endpoint on a free
            # port (its default, 8787, is often taken by another cluster). No statistical
            # profiler on the workers (a stack sample every 10 ms, for a dashboard nobody
            # sees): measured, it cost about 5 % of each point's CPU time.
            with dask.config.set({"distributed.worker.profile.enabled": False}), _workers_ignore_sigint():
                self.cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                            host="127.0.0.1", dashboard_address=None,
                                            scheduler_kwargs={"dashboard": False,
                                                              "dashboard_address": "127.0.0.1:0"},
                                            silence_logs=logging.ERROR)
            try:
                self.client = Client(self.cluster)
            except BaseException:
                self.cluster.close()
                raise
            self.where = f"an embedded LocalCluster of {n} worker process(es)"
        else:
            try:
                self.client = Client(scheduler, timeout=_CONNECT_TIMEOUT)
            except (OSError, TimeoutError) as exc:
                raise ValueError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
            try:
                self.client.wait_for_workers(1, timeout=_WORKER_TIMEOUT)
                versions = self.client.run(_worker_version)
            except TimeoutError:
                self.close()
                raise ValueError(f"the Dask scheduler at {scheduler} has no workers "
                                 f"(waited {_WORKER_TIMEOUT:g} s)") from None
            except Exception as exc:  # a worker without this package
                self.close()
                raise ValueError(f"the workers of {scheduler} cannot run twr_opt "
                                 f"({type(exc).__name__}: {exc}); install it there") from None
            other = {w: v for w, v in versions.items() if v != __version__}
            if other:
                self.close()
                raise ValueError(f"workers run another twr_opt version than {__version__}: {other}")
            self.where = f"the Dask scheduler at {scheduler} ({len(versions)} worker(s))"

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def run_sweep(definition: SweepDefinition, out_dir: str | Path, *, scheduler: str | None = None,
              workers: int | None = None, warm: bool = True, retry_failed: bool = False,
              figures: bool = True, report: Callable[[str], None] = _stderr,
              every: float = 1.0) -> SweepOutcome:
    """Solve every point of ``definition`` not yet done in ``out_dir`` (module notes).

    Parameters
    ----------
    definition : SweepDefinition
    out_dir : path
        Output directory: created, or resumed (``store.py``).
    scheduler : str, optional
        Address of an existing Dask scheduler; default an embedded LocalCluster.
    workers : int, optional
        Worker processes of the embedded cluster (default ``os.cpu_count()``).
    warm : bool
        Re-solve warm across a worker's points (default); False solves each cold.
    retry_failed : bool
        Solve the failed points of an earlier run again.
    figures : bool
        Write the summary figures when the grid is complete.
    report : callable
        Takes the progress lines.
    every : float
        Seconds between progress lines.
    """
    require_dask()
    if scheduler is not None and workers is not None:
        raise ValueError("the number of workers is the cluster's own with a scheduler address")
    if workers is not None:
        workers = check_integer("workers", workers, minimum=1)
    clock = time.perf_counter()
    # As a context: a Ctrl-C on the way leaves the manifest 'interrupted', with what it has.
    with SweepStore(out_dir, definition) as store:
        points = definition.points()
        pending = definition.submission_order(store.pending(points, retry_failed))
        resumed = len(store.rows)
        if resumed:
            report(f"resuming {store.out_dir}: {len(points) - len(pending)} of {len(points)} points done, "
                   f"{len(pending)} to solve")
        startup = 0.0
        if pending:
            startup = _solve_on_dask(definition, store, pending, len(points), scheduler, workers, warm,
                                     report, every, clock)
        counts = store.finish(points)
        rows = [store.rows[p.id] for p in points if p.id in store.rows]
        written = []
        if figures and counts["done"] == len(points):
            written = write_figures(definition, rows, store.out_dir)
    return SweepOutcome(out_dir=store.out_dir, rows=rows, counts=counts, solved=len(pending),
                        resumed=resumed, elapsed=time.perf_counter() - clock, startup=startup,
                        figures=written)


class _Costs:
    """Running estimates of what building a problem and solving a point cost.

    A worker that takes points of a problem it has not built pays the build
    and the warm solver's construction (about as much again, measured),
    ``C``; splitting a block of ``R`` points of cost ``t`` each pays off when
    ``C + t R / 2 < t R``, i.e. ``R > 2 C / t``: the dispatcher's ``foreign_min``.
    """

    def __init__(self):
        self.builds: list[float] = []
        self.points: list[float] = []

    def add(self, row: dict) -> int:
        if "wall_time" in row:  # not a row made up for a task that did not run
            build = row["build_time"]
            (self.builds if build > 0 else self.points).append(build if build > 0 else row["wall_time"])
        if not self.builds or not self.points:
            return _FOREIGN_MIN
        switch = 2.0 * statistics.median(self.builds)
        point = max(statistics.median(self.points), 1e-3)
        return max(2, math.ceil(2.0 * switch / point))


def _live_workers(client) -> dict[str, int]:
    """Address -> threads of the workers the scheduler knows now."""
    info = client.scheduler_info(n_workers=-1)["workers"]
    return {address: int(w.get("nthreads", 1)) for address, w in info.items()}


def _solve_on_dask(definition, store, pending, total, scheduler, workers, warm, report, every,
                   clock) -> float:
    from distributed import wait

    cluster = _Cluster(scheduler, workers)
    try:
        startup = time.perf_counter() - clock
        report(f"{len(pending)} point(s) on {cluster.where}")
        pending_ids = {p.id for p in pending}
        failed_before = sum(not r["success"] for i, r in store.rows.items() if i not in pending_ids)
        progress = SweepProgress(total, total - len(pending), failed_before, report, every)
        client, run = cluster.client, uuid.uuid4().hex[:8]
        live = _live_workers(client)
        keys = {}
        groups = [keys.setdefault(definition.structure_key(definition.inputs(p)), len(keys))
                  for p in pending]
        dispatcher = BlockDispatcher(len(pending), sorted(live), groups)
        dispatcher.foreign_min = _FOREIGN_MIN
        costs = _Costs()
        in_flight: dict = {}  # future -> (point, worker asked for)
        load = dict.fromkeys(live, 0)
        checked, alone_since = time.perf_counter(), None

        def top_up() -> None:
            for address, threads in live.items():
                while load.get(address, 0) < threads + _DEPTH:  # queued behind each running
                    k = dispatcher.take(address)
                    if k is None:
                        break
                    point = pending[k]
                    future = client.submit(solve_point, definition, point, warm, pure=False,
                                           key=f"twr-sweep-{run}-{point.index}-{point.id}",
                                           workers=[address], allow_other_workers=True)
                    in_flight[future] = (point, address)
                    load[address] = load.get(address, 0) + 1

        top_up()
        while in_flight or dispatcher.remaining:
            if not in_flight:  # work left and nobody to give it to
                try:
                    client.wait_for_workers(1, timeout=_WORKER_TIMEOUT)
                except TimeoutError:
                    raise ValueError(f"the cluster lost all its workers with {dispatcher.remaining} "
                                     "point(s) left; run again to resume") from None
            else:
                try:
                    done = wait(list(in_flight), timeout=_POLL, return_when="FIRST_COMPLETED").done
                except TimeoutError:
                    done = set()
                except Exception:  # futures cancelled under us (a scheduler restart): error rows
                    done = {f for f in in_flight if f.cancelled()}
                    if not done:
                        raise
                for future in done:
                    point, address = in_flight.pop(future)
                    load[address] -= 1
                    try:
                        row = future.result()
                    except Exception as exc:  # a lost worker, a task that could not run
                        row = _error_row(definition, point, exc)
                    row["attempt"] = store.next_attempt(point.id)
                    store.append(row)
                    progress.update(bool(row["success"]))
                    dispatcher.foreign_min = costs.add(row)
            if time.perf_counter() - checked > _POLL or not in_flight:
                checked = time.perf_counter()
                now = _live_workers(client)
                for gone in set(live) - set(now):
                    dispatcher.release(gone)
                live = now
                if live:
                    alone_since = None
                elif alone_since is None:
                    alone_since = checked
                elif checked - alone_since > _WORKER_TIMEOUT:
                    raise ValueError(f"the cluster has had no workers for {_WORKER_TIMEOUT:g} s, with "
                                     f"{len(in_flight) + dispatcher.remaining} point(s) left; "
                                     "run again to resume")
            top_up()
        return startup
    finally:
        cluster.close()


def _error_row(definition: SweepDefinition, point: SweepPoint, exc: BaseException) -> dict:
    """The row of a point whose task raised (status ``error``: retried on resume)."""
    message = " ".join(f"{type(exc).__name__}: {exc}".split())
    return ({"id": point.id, "index": point.index, "layout": point.layout.value}
            | definition.inputs(point).values() | dict(point.varied)
            | {"success": False, "status": RETRIED_STATUS, "message": message,
               "finished_at": datetime.now(UTC).isoformat(timespec="microseconds")})


def solve_serial(definition: SweepDefinition, points: list[SweepPoint] | None = None,
                 warm: bool = True) -> list[dict]:
    """The same points solved one after the other in this process (rows in the order given).

    The reference for the distributed runs and the benchmark: the same
    ``worker.solve_point`` with this process's problem cache.
    """
    points = definition.submission_order(definition.points()) if points is None else points
    return [solve_point(definition, p, warm) | {"attempt": 1} for p in points]
