"""Executors: run trials in parallel behind one interface.

* :class:`LocalExecutor` (the default): a :class:`concurrent.futures.ProcessPoolExecutor` on
  this machine.
* :class:`RayExecutor`: Ray tasks on a running cluster (``address``) or on a local Ray started
  for the run (the optional extra ``ray``).

Both hand each finished trial's record to a callback in the calling thread as soon as it is
done, keep at most ``workers`` trials in flight, and never stop for a failing trial: a trial
that raises is recorded by :func:`~tamp_chairs.experiments.trial.run_trial` itself; a worker
that dies (segfault, out of memory) or overruns its hard limit
(:func:`~tamp_chairs.experiments.trial.hard_limit`) is killed and recorded by the executor.
"""

from __future__ import annotations

import abc
import collections
import contextlib
import logging
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from types import FrameType
from typing import Any, ClassVar

from tamp_chairs.closing import Closing
from tamp_chairs.errors import BackendMissing, ConfigError
from tamp_chairs.experiments.trial import failure_record, hard_limit, run_trial
from tamp_chairs.memory import keep_freed_memory

__all__ = ["EXECUTORS", "Executor", "LocalExecutor", "RayExecutor", "make_executor"]

log = logging.getLogger(__name__)

Spec = Mapping[str, Any]
OnRecord = Callable[[dict[str, Any]], None]
_POLL_S = 0.25  # how often the executors look for overdue trials [s]


class Executor(Closing):
    """Runs trials and reports each record as it finishes.

    Attributes:
        name: the executor's name on the command line (``--executor``).
        workers: how many trials run at once.
    """

    name: ClassVar[str]
    workers: int

    @abc.abstractmethod
    def run(self, trials: Sequence[Spec], on_record: OnRecord) -> None:
        """Run every trial (mappings for :func:`run_trial`); call ``on_record`` with each
        record, in the calling thread, as it finishes (in completion order)."""

    def close(self) -> None:
        """Release what the executor holds (processes, a Ray session); nothing by default."""


def _init_worker() -> None:
    """Keep workers' logging to errors (the parent owns the terminal and the progress bar), keep
    freed memory as the command line does (:mod:`tamp_chairs.memory`), and end the worker as
    soon as its parent dies (even by SIGKILL), not after its trial."""
    keep_freed_memory()
    logging.basicConfig(level=logging.ERROR, format="%(levelname)s %(name)s: %(message)s")
    logging.getLogger().setLevel(logging.ERROR)
    parent = multiprocessing.parent_process()
    if parent is not None:

        def _watch() -> None:
            parent.join()
            os._exit(3)

        threading.Thread(target=_watch, name="parent-watch", daemon=True).start()


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """Turn SIGTERM into KeyboardInterrupt while trials run, so that a terminated run kills its
    workers on the way out (a no-op off the main thread)."""

    def _raise(signum: int, frame: FrameType | None) -> None:
        raise KeyboardInterrupt(f"signal {signum}")

    try:
        previous = signal.signal(signal.SIGTERM, _raise)
    except ValueError:
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _mp_context() -> multiprocessing.context.BaseContext:
    """``forkserver`` where it exists (workers start from a clean, preloaded process; no fork
    of a threaded parent), else ``spawn``."""
    if sys.platform != "win32" and "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["tamp_chairs.experiments.trial", "tamp_chairs.solve"])
        return ctx
    return multiprocessing.get_context("spawn")


class LocalExecutor(Executor):
    """A pool of worker processes on this machine.

    A worker whose trial overruns :func:`hard_limit` is killed (which breaks the pool: the
    other trials in flight are re-queued on a fresh pool and re-run).  When the pool breaks
    without a kill (a worker died), the trials that were in flight are re-run one at a time;
    the one that kills its worker alone is recorded as an error.

    Args:
        workers: parallel trials (default: the number of CPUs).
    """

    name = "local"

    def __init__(self, workers: int | None = None) -> None:
        self.workers = max(1, workers or os.cpu_count() or 1)

    def run(self, trials: Sequence[Spec], on_record: OnRecord) -> None:
        """See :meth:`Executor.run`."""
        pending: collections.deque[Spec] = collections.deque(trials)
        suspects: set[str] = set()
        with _sigterm_as_interrupt():
            while pending:
                self._pool_run(pending, suspects, on_record)

    def _pool_run(
        self, pending: collections.deque[Spec], suspects: set[str], on_record: OnRecord
    ) -> None:
        """Run trials from ``pending`` on one pool until it is empty or the pool breaks."""
        # one fresh process per trial: OMPL seeds its RNG once per process, so a trial's
        # result must not depend on which trials its worker ran before
        pool = ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=_mp_context(),
            initializer=_init_worker,
            max_tasks_per_child=1,  # Python >= 3.11, which the package requires
        )
        inflight: dict[Future[dict[str, Any]], tuple[Spec, float]] = {}
        try:
            while pending or inflight:
                isolate = bool(suspects) and (
                    any(s["trial_id"] in suspects for s in pending)
                    or any(s["trial_id"] in suspects for s, _ in inflight.values())
                )
                cap = 1 if isolate else self.workers
                while pending and len(inflight) < cap:
                    spec = _pop_suspect_first(pending, suspects)
                    inflight[pool.submit(run_trial, spec)] = (spec, time.monotonic())
                done, _ = wait(list(inflight), timeout=_POLL_S, return_when=FIRST_COMPLETED)
                broken = False
                for fut in done:
                    spec, t0 = inflight.pop(fut)
                    try:
                        record = fut.result()
                    except BrokenProcessPool:
                        broken = True
                        inflight[fut] = (spec, t0)
                        continue
                    except Exception as exc:  # e.g. a spec that does not pickle
                        record = failure_record(
                            spec, "error", f"{type(exc).__name__}: {exc}", time.monotonic() - t0
                        )
                    suspects.discard(str(spec["trial_id"]))
                    on_record(record)
                if broken:
                    self._after_break(inflight, pending, suspects, on_record)
                    return
                now = time.monotonic()
                overdue = [
                    f
                    for f, (s, t0) in inflight.items()
                    if now - t0 > hard_limit(float(s["time_limit_s"]))
                ]
                if overdue:
                    _kill_workers(pool)
                    for f in overdue:
                        spec, t0 = inflight.pop(f)
                        log.warning(
                            "trial %s overran its hard limit: worker killed", spec["trial_id"]
                        )
                        on_record(
                            failure_record(
                                spec,
                                "timeout",
                                f"killed after {now - t0:.0f} s (hard limit "
                                f"{hard_limit(float(spec['time_limit_s'])):.0f} s)",
                                now - t0,
                            )
                        )
                    for spec, _ in inflight.values():  # innocent: run again
                        pending.appendleft(spec)
                    inflight.clear()
                    return
        except BaseException:
            _kill_workers(pool)
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)

    @staticmethod
    def _after_break(
        inflight: dict[Future[dict[str, Any]], tuple[Spec, float]],
        pending: collections.deque[Spec],
        suspects: set[str],
        on_record: OnRecord,
    ) -> None:
        """A worker died: record the culprit when it is known, else re-queue to isolate it."""
        specs = [(s, t0) for s, t0 in inflight.values()]
        inflight.clear()
        if len(specs) == 1:
            spec, t0 = specs[0]
            suspects.discard(str(spec["trial_id"]))
            on_record(
                failure_record(
                    spec,
                    "error",
                    "the worker process died (crash or out of memory)",
                    time.monotonic() - t0,
                )
            )
            return
        for spec, _ in specs:
            suspects.add(str(spec["trial_id"]))
            pending.appendleft(spec)
        log.warning("a worker died; re-running %d trials one at a time", len(specs))


def _pop_suspect_first(pending: collections.deque[Spec], suspects: set[str]) -> Spec:
    for i, spec in enumerate(pending):
        if spec["trial_id"] in suspects:
            del pending[i]
            return spec
    return pending.popleft()


def _kill_workers(pool: ProcessPoolExecutor) -> None:
    """Kill every worker of ``pool`` (the stdlib has no way to stop one running call)."""
    processes: Mapping[int, Any] = getattr(pool, "_processes", None) or {}
    for proc in list(processes.values()):
        with contextlib.suppress(OSError, AttributeError):
            proc.kill()


class RayExecutor(Executor):
    """Ray tasks, one CPU each, on the cluster at ``address`` or on a local Ray.

    The package must be importable on every node (installed, or the same checkout on a shared
    file system); domain files travel as text, so nodes need not see the driver's files.  A trial
    past its hard limit is cancelled with ``force=True`` (its worker is killed).

    Args:
        workers: trials in flight (default: the cluster's CPUs).
        address: a running cluster (``ray://host:10001`` or ``host:6379``, or ``auto``);
            ``None`` starts a local Ray with ``workers`` CPUs for this run.

    Raises:
        BackendMissing: ray is not installed.
    """

    name = "ray"

    def __init__(self, workers: int | None = None, address: str | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise BackendMissing("ray", "the ray executor (tamp-chairs[ray])") from None
        self._ray: Any = ray
        self.address = address
        self._requested = workers
        self.workers = max(1, workers or os.cpu_count() or 1)
        self._started = False

    def _connect(self) -> None:
        ray = self._ray
        if ray.is_initialized():
            return
        kwargs: dict[str, Any] = {
            "include_dashboard": False,
            "log_to_driver": False,
            "logging_level": logging.WARNING,
        }
        if self.address:
            kwargs["address"] = self.address
        else:
            kwargs["num_cpus"] = self.workers
        t0 = time.perf_counter()
        ray.init(**kwargs)
        self._started = True
        if self._requested is None:
            self.workers = max(1, int(ray.cluster_resources().get("CPU", 1)))
        log.info("ray ready in %.1f s, %d trials in flight", time.perf_counter() - t0, self.workers)

    def run(self, trials: Sequence[Spec], on_record: OnRecord) -> None:
        """See :meth:`Executor.run`."""
        ray = self._ray
        self._connect()
        remote = ray.remote(num_cpus=1, max_retries=0)(run_trial)
        pending = collections.deque(trials)
        inflight: dict[Any, tuple[Spec, float]] = {}
        try:
            while pending or inflight:
                while pending and len(inflight) < self.workers:
                    spec = pending.popleft()
                    inflight[remote.remote(dict(spec))] = (spec, time.monotonic())
                ready, _ = ray.wait(list(inflight), num_returns=1, timeout=_POLL_S)
                for ref in ready:
                    spec, t0 = inflight.pop(ref)
                    try:
                        record = ray.get(ref)
                    except Exception as exc:  # worker crashed, task cancelled, ...
                        record = failure_record(
                            spec, "error", f"{type(exc).__name__}: {exc}", time.monotonic() - t0
                        )
                    on_record(record)
                now = time.monotonic()
                for ref, (spec, t0) in list(inflight.items()):
                    if now - t0 > hard_limit(float(spec["time_limit_s"])):
                        ray.cancel(ref, force=True)
                        del inflight[ref]
                        on_record(
                            failure_record(
                                spec, "timeout", f"cancelled after {now - t0:.0f} s", now - t0
                            )
                        )
        except BaseException:
            for ref in inflight:
                ray.cancel(ref, force=True)
            raise

    def close(self) -> None:
        """Shut down the Ray session this executor started (a joined cluster stays up)."""
        if self._started:
            self._ray.shutdown()
            self._started = False


EXECUTORS: dict[str, type[Executor]] = {"local": LocalExecutor, "ray": RayExecutor}


def make_executor(name: str, workers: int | None = None, address: str | None = None) -> Executor:
    """The executor called ``name`` (``local`` or ``ray``).

    Raises:
        ConfigError: an unknown name, or ``address`` given to the local executor.
        BackendMissing: ``ray`` without ray installed.
    """
    if name == "local":
        if address:
            raise ConfigError("--address needs --executor ray")
        return LocalExecutor(workers)
    if name == "ray":
        return RayExecutor(workers, address)
    raise ConfigError(f"unknown executor {name!r}; known: {', '.join(sorted(EXECUTORS))}")
