"""Where a campaign's trials run: a pool of local worker processes, or Ray tasks on a cluster.

Both backends take the same work (trial ids with their :class:`~autotrans.experiments.trial.TrialSpec`)
and hand each finished trial's outcome to the driver's callback as soon as it is known, so the
driver appends it to ``results.jsonl`` at once. A trial is a pure function of its spec, so which
worker runs it, and when, does not change its result.

The local pool is ours rather than :class:`concurrent.futures.ProcessPoolExecutor` because that pool
breaks as a whole when one worker dies and cannot stop one task that overruns: here each worker is a
spawned process running one trial at a time, a worker that dies (a crash in native code, the
out-of-memory killer) has its trial recorded as crashed and is replaced, and a trial past the wall-clock
budget has its worker killed and replaced. Workers ignore Ctrl-C (the terminal sends it to the whole
process group; the driver stops them) and end themselves when the driver dies, so a campaign killed
with SIGKILL leaves no trial running that its resumed run would start again.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any

from autotrans.errors import InputError
from autotrans.experiments.trial import TrialSpec

#: A trial's outcome as a worker reports it: status, reason, wall time, and (when written) metrics and errors.
Outcome = dict[str, Any]

#: Runs one trial in a worker and returns its outcome (a top-level function, so spawned processes and Ray can load it).
Execute = Callable[[TrialSpec], Outcome]

#: Trial statuses the campaign adds to the tree's own (SUCCESS, FAILURE, BUDGET, ERROR).
CRASHED, OVER_BUDGET = "CRASHED", "OVER_BUDGET"

#: How often (s) a worker checks that its driver is still alive.
PARENT_CHECK_PERIOD_S = 0.5


def read_json_file(path: Path) -> Any:
    """The JSON content of ``path``, or None when it is missing or unreadable (a trial killed while writing)."""
    import json

    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def folder_outcome(folder: Path | None) -> Outcome:
    """What a trial's run folder tells: its metrics (``metrics.json``) and the leaves' error codes (``result.json``)."""
    if folder is None:
        return {}
    found: Outcome = {}
    metrics = read_json_file(folder / "metrics.json")
    if isinstance(metrics, dict):
        found["metrics"] = metrics
    result = read_json_file(folder / "result.json")
    if isinstance(result, dict) and isinstance(result.get("errors"), list):
        found["errors"] = result["errors"]
    return found


def execute_trial(spec: TrialSpec) -> Outcome:
    """Run one trial (:func:`~autotrans.experiments.trial.run_trial`): its status and reason."""
    from autotrans.experiments.trial import run_trial

    result = run_trial(spec)
    return {"status": result.status, "reason": result.run.reason}


def run_safely(execute: Execute, spec: TrialSpec) -> Outcome:
    """``execute(spec)`` in a worker, never raising: a trial that raises is CRASHED with the exception as its reason.

    The outcome gets the trial's wall time and what its run folder holds (:func:`folder_outcome`).
    """
    started = time.monotonic()
    try:
        outcome = dict(execute(spec))
    except InputError as error:
        outcome = {"status": CRASHED, "reason": "refused: " + "; ".join(error.problems)}
    except Exception as error:  # noqa: BLE001 - any failure of one trial is recorded, and the campaign goes on
        where = traceback.extract_tb(error.__traceback__)[-1]
        outcome = {"status": CRASHED, "reason": f"{type(error).__name__}: {error} ({where.filename}:{where.lineno})"}
    outcome["wall_time_s"] = round(time.monotonic() - started, 3)
    return {**outcome, **folder_outcome(spec.out)}


@dataclass(frozen=True)
class Task:
    """One trial to run: its id (the campaign's key) and its spec."""

    trial_id: str
    spec: TrialSpec


#: The driver's callback for a finished trial: its task and outcome.
OnDone = Callable[[Task, Outcome], None]


def _watch_parent(parent: int) -> None:
    """End this worker when its driver is gone (the driver was killed and this process was handed to init)."""
    while True:
        time.sleep(PARENT_CHECK_PERIOD_S)
        if os.getppid() != parent:
            os._exit(1)


def _worker_main(connection: Connection, execute: Execute, parent: int) -> None:
    """A worker process: run the trials the driver sends, one at a time, until it sends None."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()
    while True:
        try:
            task = connection.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        connection.send((task.trial_id, run_safely(execute, task.spec)))


class _Worker:
    """One worker process of the local pool, and the trial it runs."""

    def __init__(self, context: Any, execute: Execute) -> None:
        self.connection, child = context.Pipe()
        self.process = context.Process(target=_worker_main, args=(child, execute, os.getpid()), daemon=True)
        self.process.start()
        child.close()
        self.task: Task | None = None
        self.started = 0.0

    def give(self, task: Task) -> None:
        self.task, self.started = task, time.monotonic()
        self.connection.send(task)

    def stop(self) -> None:
        """Kill the process at once (a trial in it is lost; its folder stays for the next run to clear)."""
        if self.process.is_alive():
            self.process.kill()
        self.process.join()
        self.connection.close()


class LocalBackend:
    """Trials in ``workers`` spawned processes on this machine."""

    def __init__(self, workers: int, wall_budget_s: float, execute: Execute = execute_trial) -> None:
        self.workers = workers
        self.wall_budget_s = wall_budget_s
        self.execute = execute

    def run(self, tasks: Iterable[Task], on_done: OnDone) -> None:
        """Run every task, calling ``on_done`` for each as it finishes; KeyboardInterrupt stops every worker."""
        pending = deque(tasks)
        context = multiprocessing.get_context("spawn")
        pool: list[_Worker] = []
        try:
            pool = [_Worker(context, self.execute) for _ in range(min(self.workers, len(pending)))]
            while pending or any(worker.task is not None for worker in pool):
                for index, worker in enumerate(pool):
                    if worker.task is None and pending:
                        if not worker.process.is_alive():  # died while idle (killed from outside): replace it
                            worker.stop()
                            pool[index] = worker = _Worker(context, self.execute)
                        worker.give(pending.popleft())
                self._wait(pool, context, on_done)
        finally:
            for worker in pool:
                worker.stop()

    def _wait(self, pool: list[_Worker], context: Any, on_done: OnDone) -> None:
        """Wait for a trial to end, or the next wall-clock deadline; report what ended and replace lost workers."""
        busy = [worker for worker in pool if worker.task is not None]
        deadline = min(worker.started for worker in busy) + self.wall_budget_s
        watched = [worker.connection for worker in busy] + [worker.process.sentinel for worker in busy]
        wait(watched, timeout=max(0.0, deadline - time.monotonic()))
        for index, worker in enumerate(pool):
            task = worker.task
            if task is None:
                continue
            outcome = self._outcome(worker, task)
            if outcome is None:
                continue
            worker.task = None
            if outcome.pop("lost", False):
                worker.stop()
                pool[index] = _Worker(context, self.execute)
                outcome.update(folder_outcome(task.spec.out))
            on_done(task, outcome)

    def _outcome(self, worker: _Worker, task: Task) -> Outcome | None:
        """The worker's trial outcome if it ended (finished, died or overran), else None."""
        elapsed = round(time.monotonic() - worker.started, 3)
        try:
            if worker.connection.poll():
                trial_id, outcome = worker.connection.recv()
                if trial_id == task.trial_id:
                    return dict(outcome)
        except (EOFError, OSError):
            pass  # the worker died while sending: as below
        if not worker.process.is_alive():
            code = worker.process.exitcode
            how = f"killed by signal {-code}" if code is not None and code < 0 else f"exit status {code}"
            reason = f"the worker process died ({how}) during the trial"
            return {"status": CRASHED, "reason": reason, "wall_time_s": elapsed, "lost": True}
        if elapsed >= self.wall_budget_s:
            worker.process.kill()
            reason = f"over the wall-clock budget of {self.wall_budget_s:g} s (experiment.trial_budget_s)"
            return {"status": OVER_BUDGET, "reason": reason, "wall_time_s": elapsed, "lost": True}
        return None


RAY_MISSING = "--backend ray needs the ray extra: pip install 'autotrans[ray]' (or pip install -e '.[ray]')"


def ray_available() -> bool:
    """Whether Ray can be imported."""
    import importlib.util

    return importlib.util.find_spec("ray") is not None


def _ray_execute(execute: Execute, spec: TrialSpec) -> Outcome:
    """The Ray task: one trial in a Ray worker."""
    return run_safely(execute, spec)


class RayBackend:
    """Trials as Ray tasks, on the cluster at ``address`` or on a local Ray started for the campaign."""

    def __init__(
        self, address: str | None, workers: int | None, wall_budget_s: float, execute: Execute = execute_trial
    ) -> None:
        """Check that Ray is there.

        Raises:
            InputError: when the ray extra is not installed.
        """
        if not ray_available():
            raise InputError(RAY_MISSING)
        self.address = address
        self.workers = workers
        self.wall_budget_s = wall_budget_s
        self.execute = execute

    def run(self, tasks: Iterable[Task], on_done: OnDone) -> None:
        """Run every task as a Ray task, calling ``on_done`` on the driver as each finishes.

        At most as many tasks are in flight as there are workers (``--workers``, else the cluster's CPUs), so a
        task starts when it is submitted and its wall-clock budget counts from then.
        """
        import importlib

        # Through import_module: mypy checks this module where the optional extra is not installed.
        ray = importlib.import_module("ray")
        started_here = not ray.is_initialized()
        if started_here:
            options: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
            if self.address is None and self.workers is not None:
                options["num_cpus"] = self.workers
            ray.init(address=self.address, **options)
        remote = ray.remote(num_cpus=1, max_retries=0)(_ray_execute)
        in_flight: dict[Any, tuple[Task, float]] = {}
        try:
            slots = self.workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
            pending = deque(tasks)
            while pending or in_flight:
                while pending and len(in_flight) < slots:
                    task = pending.popleft()
                    in_flight[remote.remote(self.execute, task.spec)] = (task, time.monotonic())
                deadline = min(start for _, start in in_flight.values()) + self.wall_budget_s
                ready, _ = ray.wait(list(in_flight), num_returns=1, timeout=max(0.0, deadline - time.monotonic()))
                for ref in ready:
                    task, start = in_flight.pop(ref)
                    on_done(task, self._result(ray, ref, task, start))
                now = time.monotonic()
                for ref, (task, start) in list(in_flight.items()):
                    if now - start >= self.wall_budget_s:
                        ray.cancel(ref, force=True)
                        del in_flight[ref]
                        reason = f"over the wall-clock budget of {self.wall_budget_s:g} s (experiment.trial_budget_s)"
                        outcome = {"status": OVER_BUDGET, "reason": reason, "wall_time_s": round(now - start, 3)}
                        on_done(task, {**outcome, **folder_outcome(task.spec.out)})
        finally:
            for ref in in_flight:
                ray.cancel(ref, force=True)
            if started_here:
                ray.shutdown()

    @staticmethod
    def _result(ray: Any, ref: Any, task: Task, start: float) -> Outcome:
        try:
            return dict(ray.get(ref))
        except ray.exceptions.RayError as error:
            first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
            reason = f"the Ray task failed ({type(error).__name__}): {first}"
            outcome = {"status": CRASHED, "reason": reason, "wall_time_s": round(time.monotonic() - start, 3)}
            return {**outcome, **folder_outcome(task.spec.out)}
