"""Trials on Dask distributed: a LocalCluster with --jobs worker processes, or a running scheduler.

One task per trial (nanuk_evaluation.evaluation.run_trial on a worker, in a worker process of its own, one
thread per worker). Rows come back as the tasks' return values and are handed to the caller as they
finish. A worker that dies loses only its trial: the scheduler's allowed-failures is set to 1, so the
trial is retried once on another (or the restarted) worker and then fails with KilledWorker, which
becomes an error row. Task exceptions are retried once too (retries=1).

Trial folders: when a worker sees the client's output folder (shared filesystem, or the LocalCluster),
it writes the trial into OUT/trials/KEY itself. Otherwise it runs the trial in a temporary folder and
returns the folder's files (recording.npz, terrain.tif, logs, trial.bag) with the row; the client writes
them into OUT/trials/KEY, so --rescore and the plots work either way (the nodes' ROS logs stay behind).

Processes: every trial's roslaunch, master and nodes carry the worker's owner tag in their environment
(nanuk_evaluation.evaluation.OWNER_ENV). Each task, each worker at start, and the client at the end kill the
processes of trials whose worker died; on Ctrl-C the client has every worker kill its own trials.
"""
from __future__ import annotations

import argparse
import functools
import logging
import re
import signal
import tempfile
import threading
import uuid
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import dask
from distributed import Client, Future, LocalCluster, as_completed
from distributed.diagnostics.plugin import WorkerPlugin
from distributed.scheduler import KilledWorker

from nanuk_evaluation.evaluation import (RunParams, TrialSpec, kill_orphaned_trials, kill_own_trials, run_trial)

LOG = logging.getLogger(__name__)

TOKEN_FILE = ".evaluate_token"     # in OUT: a worker that reads the client's token shares OUT with it
WORKER_WAIT_S = 60.0               # wall seconds for a remote scheduler to have at least one worker
CONNECT_TIMEOUT_S = 10.0           # wall seconds to reach a remote scheduler
SCHEDULER_RE = re.compile(r"^(tcp|tls)://(\[[0-9a-fA-F:]+\]|[A-Za-z0-9.\-_]+):(\d{1,5})$")


class DispatchError(RuntimeError):
    """The cluster cannot be used (no scheduler, no workers, workers without the workspace): bad input."""


def scheduler_address(text: str) -> str:
    """argparse type of --scheduler: tcp://HOST:PORT (or tls://)."""
    m = SCHEDULER_RE.match(text.strip())
    if not m or not 0 < int(m.group(3)) < 65536:
        raise argparse.ArgumentTypeError(
            f"expected a Dask scheduler address tcp://HOST:PORT (e.g. tcp://10.0.0.5:8786), got {text!r}")
    return text.strip()


class TrialCleanup(WorkerPlugin):
    """On each worker: Ctrl-C belongs to the client (which stops the trials), the processes of trials
    whose worker died are killed at start, this worker's own trials when it closes."""

    name = "nanuk-trial-cleanup"

    def setup(self, worker) -> None:
        if getattr(worker, "nanny", None) and threading.current_thread() is threading.main_thread():
            # A LocalCluster's workers share the terminal's process group: without this a Ctrl-C would
            # kill them mid-trial, leaving the trials' processes for the client to find. Under a nanny
            # only: the nanny stops its worker on Ctrl-C, a `dask-worker --no-nanny` needs the signal.
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        kill_orphaned_trials()

    def teardown(self, worker) -> None:
        kill_own_trials()


def run_trial_task(spec: TrialSpec, out: str, token: str, rp: RunParams) -> dict:
    """A worker's task: one trial, in OUT/trials/KEY when OUT is shared, else in a temporary folder whose
    files come back in row['files'] (name -> bytes)."""
    kill_orphaned_trials()   # a worker that died here before left its trial running
    # a spec with its own run (nanuk_evaluation.missions.MissionSpec) runs that; a TrialSpec runs run_trial
    run = spec.run if hasattr(spec, "run") else functools.partial(run_trial, spec)
    token_file = Path(out) / TOKEN_FILE
    if token_file.is_file() and token_file.read_text().strip() == token:
        return run(Path(out) / "trials" / spec.key, rp)
    with tempfile.TemporaryDirectory(prefix="nanuk_trial_") as tmp:
        trial_dir = Path(tmp) / spec.key
        row = run(trial_dir, rp)
        row["files"] = {f.name: f.read_bytes() for f in trial_dir.iterdir() if f.is_file()}
        row["worker_dir"] = str(trial_dir)
        return row


def _worker_check() -> Callable[[], str]:
    def check() -> str:
        """On a worker: '' when it can run trials, else what is missing. Nested, so it is sent by value and
        runs even where nanuk_evaluation does not import."""
        import shutil
        import subprocess
        try:
            import nanuk_evaluation.evaluation  # noqa: F401
        except ImportError as exc:
            return f"cannot import nanuk_evaluation ({exc})"
        if shutil.which("roslaunch") is None:
            return "no roslaunch on PATH"
        if subprocess.run(["rospack", "find", "nanuk_evaluation"], capture_output=True).returncode != 0:
            return "rospack does not find nanuk_evaluation"
        return ""
    return check


def _set_allowed_failures(n: int) -> Callable:
    def set_it(dask_scheduler) -> int:   # defined inside so that it is sent by value to the scheduler
        old = dask_scheduler.allowed_failures
        dask_scheduler.allowed_failures = n
        return old
    return set_it


@contextmanager
def open_client(scheduler: str | None, jobs: int) -> Iterator[Client]:
    """A client of SCHEDULER, or of a LocalCluster of JOBS single-thread worker processes; closed (the
    LocalCluster with its workers) on exit, after which orphaned trial processes here are killed."""
    cluster = None
    if scheduler:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError) as exc:
            raise DispatchError(f"no Dask scheduler answers at {scheduler} ({exc}); start one there with "
                                "`dask-scheduler --port 8786` or fix --scheduler") from None
    else:
        with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
            cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, host="127.0.0.1",
                                   dashboard_address=None, memory_limit=0)   # trials run in subprocesses
        client = Client(cluster)
    try:
        _prepare(client, scheduler)
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
        kill_orphaned_trials()


def _prepare(client: Client, scheduler: str | None) -> None:
    """Workers present and able to run trials; a dead worker's trial is retried once; cleanup plugin."""
    if scheduler:
        try:
            client.wait_for_workers(1, timeout=WORKER_WAIT_S)
        except TimeoutError:
            raise DispatchError(f"the scheduler at {scheduler} has no workers after {WORKER_WAIT_S:.0f} s; start "
                                f"some with `dask-worker {scheduler} --nthreads 1 --nworkers N` in a shell where "
                                "the workspace is sourced") from None
        old = client.run_on_scheduler(_set_allowed_failures(1))
        if old != 1:
            LOG.info("scheduler allowed-failures %s -> 1: a trial whose worker dies is retried once", old)
    bad = {w: why for w, why in client.run(_worker_check()).items() if why}
    if bad:
        raise DispatchError("workers that cannot run trials: " + "; ".join(f"{w}: {why}" for w, why in bad.items())
                            + ". Start dask-worker in a shell where `source devel/setup.bash` of a built "
                            "workspace was run")
    client.register_worker_plugin(TrialCleanup(), name=TrialCleanup.name)
    LOG.info("Dask: %d workers (%s)", len(client.scheduler_info()["workers"]), scheduler or "LocalCluster")


def _error_row(spec: TrialSpec, why: str) -> dict:
    return {"key": spec.key, "terrain": spec.terrain, "seed": spec.seed, "method": spec.method,
            "odometry": spec.odometry, "status": "error", "error": why}


def _keep_files(row: dict, trial_dir: Path) -> dict:
    """Write the files a worker without OUT returned into the trial folder; the row without them."""
    files = row.pop("files", None)
    worker_dir = row.pop("worker_dir", None)
    if files is not None:
        trial_dir.mkdir(parents=True, exist_ok=True)
        for name, data in files.items():
            (trial_dir / name).write_bytes(data)
        if worker_dir and "error" in row:
            row["error"] = row["error"].replace(worker_dir, str(trial_dir))
    return row


def run_all(client: Client, specs: list[TrialSpec], out: Path, rp: RunParams,
            on_row: Callable[[TrialSpec, dict], None]) -> None:
    """Run every trial on the cluster; on_row(spec, row) as each finishes. On KeyboardInterrupt: cancel
    the queued trials, stop the running ones on every worker, re-raise."""
    token = uuid.uuid4().hex
    (out / TOKEN_FILE).write_text(token + "\n")
    futures: dict[Future, TrialSpec] = {
        client.submit(run_trial_task, s, str(out), token, rp, key=f"trial-{s.key}-{uuid.uuid4().hex[:8]}",
                      pure=False, retries=1): s for s in specs}
    try:
        for fut in as_completed(futures):
            s = futures[fut]
            try:
                row = _keep_files(fut.result(), out / "trials" / s.key)
            except KilledWorker as exc:
                row = _error_row(s, f"the worker running it died, and again on the retry ({exc})")
            except Exception as exc:   # noqa: BLE001 - a trial that crashed its task is a failed trial
                row = _error_row(s, f"the trial's task failed twice: {exc!r}")
            on_row(s, row)
    except KeyboardInterrupt:
        LOG.warning("interrupted: cancelling queued trials and stopping the running ones")
        client.cancel(list(futures))
        try:
            client.run(kill_own_trials)
        except Exception as exc:   # noqa: BLE001 - the cluster may be going down too; cleanup goes on
            LOG.warning("could not reach every worker to stop its trials: %r", exc)
        raise
