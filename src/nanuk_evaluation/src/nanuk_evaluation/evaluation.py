"""Trials of the evaluation protocol (docs/evaluation.md): run one with the real stack, score it.

A trial is (terrain, seed, method). The terrain is built here with the simulator's own generator
(nanuk_sim.sources.make_terrain) and written as a terrain GeoTIFF into the trial folder; the simulator
is started on that file, so the ground truth the metrics use is exactly the terrain that was simulated.
Each trial runs `roslaunch nanuk_evaluation sim_stack.launch` under its own ROS master port, with
`trial_recorder` collecting ground truth until the trial ends.
"""
from __future__ import annotations

import atexit
import functools
import hashlib
import json
import logging
import os
import pickle
import signal
import socket
import subprocess
import threading
import time
import xmlrpc.client
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from nanuk_evaluation.metrics import MetricParams, Trajectory, evaluate_trial, mover_inputs
from nanuk_evaluation.metrics import localisation_error
from nanuk_evaluation.procfs import environ_entries as _environ_entries
from nanuk_evaluation.procfs import master_entries
from nanuk_evaluation.procfs import pids as _pids
from nanuk_sim.geotiff import read_terrain_tif, write_terrain_tif
from nanuk_sim.procedural import KINDS, CourseParams
from nanuk_sim.sources import make_terrain

LOG = logging.getLogger(__name__)

DEFAULT_ODOMETRY = "realistic"
ODOMETRY_MODES = ("realistic", "perfect")
# The owner tag each trial's processes carry in their environment: the runner process's pid and start
# time, so a runner that died (a Dask worker killed mid-trial) leaves processes that can be found and killed.
OWNER_ENV = "NANUK_EVAL_OWNER"
LAUNCH_PACKAGE = "nanuk_evaluation"   # holds sim_stack.launch and trial_recorder


@dataclass(frozen=True)
class TrialSpec:
    """One trial: a procedural kind or a terrain file, a seed, a method."""

    terrain: str                       # a procedural kind (flat, pits, ...), file:/path/terrain.tif or
                                       # bundle:/path/costmap_dir (a DEM bundle cropped along its path)
    seed: int
    method: str                        # baseline | paper | any method sim_stack.launch knows
    start: tuple[float, float] | None = None   # terrain files only: start x, y (m, the file's metres)
    goal: tuple[float, float] | None = None    # terrain files only: goal x, y (m)
    odometry: str = DEFAULT_ODOMETRY           # realistic (simulated wheel odometry) | perfect (odom = truth)
    record_bag: bool = False                   # also record the trial's topics into trial.bag (not in the key)

    @property
    def key(self) -> str:
        # The default odometry adds nothing, so output folders made before the option existed still resume.
        suffix = "" if self.odometry == DEFAULT_ODOMETRY else f"__{self.odometry}"
        return f"{terrain_label(self.terrain)}__s{self.seed}__{self.method}{suffix}"


def terrain_label(terrain: str) -> str:
    """Short name of a terrain source: the kind, the file's stem, or bundle-<folder>."""
    if terrain.startswith("file:"):
        return Path(terrain[5:]).stem
    if terrain.startswith("bundle:"):
        return "bundle-" + Path(terrain[7:]).name
    return terrain


@dataclass
class RunParams:
    """How trials are run."""

    course: CourseParams = field(default_factory=CourseParams)
    time_limit_s: float = 150.0        # sim seconds before a trial counts as not reaching the goal
    wall_timeout_s: float = 900.0      # wall seconds before a trial is abandoned (a failure, logged)
    real_time_factor: float = 0.0      # 0 = as fast as possible
    linear_speed: float = 0.8          # adjuster cruise speed (m/s)
    startup_timeout_s: float = 60.0    # wall seconds for the stack to come up
    odometry: str = DEFAULT_ODOMETRY   # realistic | perfect; every TrialSpec of the run carries it too
    record_bag: bool = False           # --record-bag: bags for the showcase trials (lowest seed per terrain)
    bag_cloud_rate_hz: float = 2.0     # bags: point clouds (points, obstacle/ground points) throttled to this (Hz, sim time)
    reuse_master: bool = True          # one ROS master per runner thread, cleaned between its trials (ReusedMaster)
    gnss_preset: str = ""              # the simulator's ~gnss/preset ('' = none, outage: nanuk_sim.gnss.GNSS_PRESETS)
    local_planner_config: str = ""     # the fused method's local planner YAML instead of the package's (absolute path)
    metrics: MetricParams = field(default_factory=MetricParams)


def free_port() -> int:
    """A TCP port nobody listens on now (the trial's ROS master)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def trial_terrain(spec: TrialSpec, course: CourseParams):
    """The terrain of a trial: from the generator for a kind, from the file otherwise."""
    if spec.terrain.startswith("file:"):
        t = read_terrain_tif(spec.terrain[5:], course.thresholds)
        if spec.start is not None:
            t.start = (spec.start[0], spec.start[1], float(np.arctan2(t.goal[1] - spec.start[1], t.goal[0] - spec.start[0])))
        if spec.goal is not None:
            t.goal = spec.goal
            t.start = (t.start[0], t.start[1], float(np.arctan2(spec.goal[1] - t.start[1], spec.goal[0] - t.start[0])))
        return t
    if spec.terrain not in KINDS and not spec.terrain.startswith("bundle:"):
        raise ValueError(f"unknown terrain {spec.terrain!r}: a kind ({', '.join(KINDS)}), file:PATH.tif or bundle:DIR")
    if spec.terrain in KINDS:
        return cached_terrain(spec.terrain, spec.seed, course)
    return make_terrain(spec.terrain, spec.seed, course)


# Procedural terrains are cached per (kind, seed): the methods of a seed, and reruns, share one generation.
TERRAIN_CACHE_ENV = "NANUK_TERRAIN_CACHE"   # the cache folder, or "off"; default ~/.cache/nanuk_evaluation/terrain
GENERATOR_MODULES = ("procedural", "terrain", "sources")   # nanuk_sim modules whose code makes a terrain


def terrain_cache_dir() -> Path | None:
    """The terrain cache folder ($NANUK_TERRAIN_CACHE, default ~/.cache/nanuk_evaluation/terrain); None when off."""
    value = os.environ.get(TERRAIN_CACHE_ENV, "")
    if value.lower() in ("off", "0", "none", "false"):
        return None
    return Path(value) if value else Path.home() / ".cache" / "nanuk_evaluation" / "terrain"


@functools.lru_cache(maxsize=1)
def generator_hash() -> str:
    """Hash of the generator's source (GENERATOR_MODULES) and of numpy's and scipy's versions: a change to any
    of them makes a new cache key, so a cached terrain is always the one the generator would make now."""
    import importlib

    import scipy
    h = hashlib.sha256(f"numpy {np.__version__} scipy {scipy.__version__}".encode())
    for name in GENERATOR_MODULES:
        h.update(Path(importlib.import_module(f"nanuk_sim.{name}").__file__).read_bytes())
    return h.hexdigest()


def terrain_cache_key(kind: str, seed: int, course: CourseParams) -> str:
    """Cache key of a procedural terrain: kind, seed, every course parameter (the dataclass's repr) and the
    generator's source hash."""
    return hashlib.sha256(f"{kind}|{int(seed)}|{course!r}|{generator_hash()}".encode()).hexdigest()[:32]


def cached_terrain(kind: str, seed: int, course: CourseParams):
    """make_terrain(kind, seed, course) through the terrain cache (a pickle of the Terrain per key, written
    atomically; an unreadable entry is regenerated and rewritten)."""
    folder = terrain_cache_dir()
    if folder is None:
        return make_terrain(kind, seed, course)
    path = folder / f"{kind}__s{int(seed)}__{terrain_cache_key(kind, seed, course)}.pickle"
    try:
        with open(path, "rb") as f:
            return pickle.load(f)
    except FileNotFoundError:
        pass
    except Exception as exc:  # noqa: BLE001 - a torn or foreign file: regenerate it
        LOG.warning("terrain cache: cannot read %s (%s); generating the terrain again", path, exc)
    terrain = make_terrain(kind, seed, course)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f"{path.name}.{os.getpid()}.{threading.get_ident()}.tmp")
        with open(tmp, "wb") as f:
            pickle.dump(terrain, f, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, path)
    except OSError as exc:
        LOG.warning("terrain cache: cannot write %s (%s); going on without caching", path, exc)
    return terrain


class _TimeoutTransport(xmlrpc.client.Transport):
    """XML-RPC over HTTP with a socket timeout (a hung node must not hang the trial's teardown)."""

    def __init__(self, timeout_s: float) -> None:
        super().__init__()
        self.timeout_s = timeout_s

    def make_connection(self, host):
        conn = super().make_connection(host)
        conn.timeout = self.timeout_s
        return conn


CALLER_ID = "/evaluate"   # the caller id of this runner's calls to a trial's master


def _master_proxy(master_uri: str, timeout_s: float = 5.0) -> xmlrpc.client.ServerProxy:
    return xmlrpc.client.ServerProxy(master_uri, transport=_TimeoutTransport(timeout_s))


def system_state(master_uri: str, timeout_s: float = 5.0) -> list | None:
    """The master's getSystemState ([publishers, subscribers, services], each [[name, [node, ...]], ...]);
    None when it does not answer."""
    try:
        code, _, state = _master_proxy(master_uri, timeout_s).getSystemState(CALLER_ID)
    except (OSError, xmlrpc.client.Error):
        return None
    return state if code == 1 else None


def graph_nodes(master_uri: str, timeout_s: float = 5.0) -> set[str]:
    """Every node with a publication, subscription or service on the master (every rospy and roscpp node
    publishes /rosout, so every running node)."""
    state = system_state(master_uri, timeout_s)
    return {n for kind in state for _, nodes in kind for n in nodes} if state else set()


def graph_namespaces(state: list | None) -> set[str]:
    """The namespaces of every topic and service name in a getSystemState answer ('/a/b/c' gives '/a' and
    '/a/b'): where a nodelet's ~ parameters live, which its manager subscribes to under the nodelet's name."""
    out: set[str] = set()
    for kind in state or []:
        for name, _ in kind:
            parts = name.strip("/").split("/")[:-1]
            out |= {"/" + "/".join(parts[:i]) for i in range(1, len(parts) + 1)}
    return out


def shutdown_nodes(master_uri: str, timeout_s: float = 5.0) -> int:
    """Ask every node on the master except /rosout (roslaunch stops it) to exit through its XML-RPC shutdown
    call, what `rosnode kill -a` does, from this process and to all nodes at once; how many were asked."""
    caller = CALLER_ID
    names = sorted(graph_nodes(master_uri, timeout_s) - {"/rosout"})
    if not names:
        return 0

    def ask(name: str) -> None:
        try:
            code, _, uri = xmlrpc.client.ServerProxy(master_uri, transport=_TimeoutTransport(timeout_s)).lookupNode(
                caller, name)
            if code == 1:
                xmlrpc.client.ServerProxy(uri, transport=_TimeoutTransport(timeout_s)).shutdown(caller, "trial ended")
        except (OSError, xmlrpc.client.Error):   # gone already, or dying: roslaunch's SIGINT follows
            pass
    threads = [threading.Thread(target=ask, args=(n,), daemon=True) for n in names]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout_s + 1.0)
    return len(names)


def stop_launch(proc: subprocess.Popen, env: dict, grace_s: float = 25.0, keep: int | None = None,
                orderly: bool = True) -> None:
    """Shut a trial's launch down: ask every node to exit (shutdown_nodes: what `rosnode kill -a` did, without
    starting a process for it), SIGINT roslaunch (it gives its nodes 15 s), then SIGTERM/SIGKILL; last, kill
    any process still on this trial's master (roslaunch starts each node in a session of its own, so signals
    to its group do not reach them). orderly False (a trial whose recording is complete: the recorder has
    exited and the bag is closed): SIGKILL roslaunch and every node at once instead. Nothing of a node's
    orderly exit is part of a trial's result, and it was most of a trial's ~1.6 CPU s of teardown (each rospy
    node unregisters its topics and services with the master one call at a time, the nodelet manager unloads
    its nodelets; measured 1.58 -> 0.82 CPU s, ~0.4 s net of the longer clean-up, docs/evaluation.md); what
    the killed nodes leave on a reused master ReusedMaster.clean removes, as it does for a node that died.
    C++ nodes write each log line at once (trial_env), so launch.log keeps their last lines."""
    if not orderly:
        _kill_processes_on(env["ROS_MASTER_URI"], keep)
        try:
            proc.wait(grace_s)
        except subprocess.TimeoutExpired:   # not on this master's environment (cannot happen with trial_env)
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        return
    if proc.poll() is None:
        shutdown_nodes(env["ROS_MASTER_URI"])
        for sig, wait in ((signal.SIGINT, grace_s), (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
            try:
                os.killpg(proc.pid, sig)
                proc.wait(wait)
                break
            except ProcessLookupError:
                break
            except subprocess.TimeoutExpired:
                continue
    _kill_processes_on(env["ROS_MASTER_URI"], keep)


def _kill_processes_on(master_uri: str, keep: int | None = None) -> int:
    """SIGKILL every process whose environment names this ROS master (leftovers of a trial), except the
    pid KEEP (a reused master); how many were signalled. roslaunch hands its nodes the URI with a trailing
    slash (http://127.0.0.1:PORT/), trial_env without: both match."""
    return _kill_where(master_entries(master_uri), keep)


def _kill_where(entries: bytes | list[bytes], keep: int | None = None) -> int:
    """SIGKILL the processes whose environment has this exact NAME=VALUE entry, or one of these (but pid KEEP);
    how many were signalled."""
    wanted = {entries} if isinstance(entries, bytes) else set(entries)
    n = 0
    for pid_dir in _pids():
        if int(pid_dir.name) != keep and wanted.intersection(_environ_entries(pid_dir)):
            try:
                os.kill(int(pid_dir.name), signal.SIGKILL)
                n += 1
            except OSError:
                continue
    return n


def process_tag(pid: int | None = None) -> str:
    """PID:START of a live process (start time in clock ticks since boot, so a reused pid does not match);
    '' when it is gone or a zombie (killed, not yet reaped by its parent)."""
    pid = os.getpid() if pid is None else pid
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()   # after the comm field
    except OSError:
        return ""
    return "" if fields[0] in ("Z", "X") else f"{pid}:{fields[19]}"   # fields 3 (state) and 22 (starttime)


def kill_own_trials() -> int:
    """Kill the processes of every trial this process runs (a Dask worker shutting down or interrupted)."""
    return _kill_where(f"{OWNER_ENV}={process_tag()}".encode())


def kill_orphaned_trials() -> int:
    """Kill trial processes whose runner is gone (a worker that died mid-trial leaves its roslaunch, master
    and nodes running, each in a session of its own); how many were killed."""
    prefix = f"{OWNER_ENV}=".encode()
    n = 0
    for pid_dir in _pids():
        tags = [e[len(prefix):].decode() for e in _environ_entries(pid_dir) if e.startswith(prefix)]
        if tags and tags[0] and process_tag(int(tags[0].split(":")[0])) != tags[0]:
            try:
                os.kill(int(pid_dir.name), signal.SIGKILL)
                n += 1
            except OSError:
                continue
    if n:
        LOG.warning("killed %d processes left by trials whose runner died", n)
    return n


# One ROS master per runner thread (a Dask worker runs one trial at a time), reused by its consecutive trials:
# starting rosmaster and roslaunch's wait for it were part of every trial's start-up. Between trials the
# graph is cleaned and checked (ReusedMaster.clean); a master that is not clean is replaced by a fresh one.
REUSE_MASTER_ENV = "NANUK_REUSE_MASTER"   # "off" (or 0/false/no): a fresh master per trial, whatever RunParams says
MASTER_START_TIMEOUT_S = 30.0             # wall s for a started rosmaster to answer
# Parameters nodes read with get_param_cached that may be unset (a subscription is registered either way):
# rospy's log handler reads this one at every log call; diagnostic_updater reads ~diagnostic_period.
CACHED_UNSET_PARAMS = ("/rosout_disable_topics_generation",)


def reuse_master_enabled(rp: RunParams) -> bool:
    """RunParams.reuse_master, unless $NANUK_REUSE_MASTER turns it off."""
    return rp.reuse_master and os.environ.get(REUSE_MASTER_ENV, "").lower() not in ("off", "0", "false", "no")


class MasterError(RuntimeError):
    """A reused master could not be started."""


class ReusedMaster:
    """A `rosmaster --core` on a free loopback port kept for a runner thread's consecutive trials (no rosout:
    roslaunch starts its core nodes only with a master of its own; nothing of the stack reads /rosout, each
    node still writes its log file and roslaunch's --screen output). It carries the runner's owner tag, so
    kill_own_trials and kill_orphaned_trials find it as they find a trial's processes."""

    def __init__(self, log_dir: Path) -> None:
        log_dir.mkdir(parents=True, exist_ok=True)
        self.port = free_port()
        self.uri = f"http://127.0.0.1:{self.port}"
        env = dict(os.environ, ROS_MASTER_URI=self.uri, ROS_IP="127.0.0.1", ROS_LOG_DIR=str(log_dir),
                   ROS_HOME=str(log_dir))
        env.pop("ROS_HOSTNAME", None)
        env[OWNER_ENV] = process_tag()
        with open(log_dir / f"rosmaster_{self.port}.log", "w") as log:
            self.proc = subprocess.Popen(["rosmaster", "--core", "-p", str(self.port), "-w", "3"], stdout=log,
                                         stderr=subprocess.STDOUT, env=env, start_new_session=True)
        self.trials = 0
        self.seen: set[str] = set()   # the nodes of the trial under way (watch)
        self.namespaces: set[str] = set()   # the namespaces of its topics and services (watch)
        t_end = time.monotonic() + MASTER_START_TIMEOUT_S
        while time.monotonic() < t_end and self.proc.poll() is None:
            try:   # our process answers: not another server that took the port first
                if _master_proxy(self.uri, 1.0).getPid(CALLER_ID)[2] == self.proc.pid:
                    return
            except (OSError, xmlrpc.client.Error):
                pass
            time.sleep(0.02)
        self.close()
        raise MasterError(f"rosmaster on port {self.port} did not answer within {MASTER_START_TIMEOUT_S:.0f} s "
                          f"(see {log_dir}/rosmaster_{self.port}.log)")

    @property
    def pid(self) -> int:
        return self.proc.pid

    def alive(self) -> bool:
        if self.proc.poll() is not None:
            return False
        try:
            return _master_proxy(self.uri, 2.0).getPid(CALLER_ID)[2] == self.proc.pid
        except (OSError, xmlrpc.client.Error):
            return False

    def watch(self) -> None:
        """Note the nodes now on the graph (called during a trial: a node that dies mid-trial may leave
        parameter subscriptions, which getSystemState does not show, behind)."""
        state = system_state(self.uri, 2.0)
        self.seen |= {n for kind in state or [] for _, nodes in kind for n in nodes}
        self.namespaces |= graph_namespaces(state)

    def clean(self) -> str:
        """After a trial's teardown (every node gone): unregister what dead nodes left (publications,
        subscriptions, services, parameter subscriptions), delete every parameter, then check the master holds
        nothing: no registration, none of the trial's nodes known (lookupNode), no parameter. '' when clean,
        else what is left (the caller then replaces the master)."""
        m = _master_proxy(self.uri, 5.0)
        try:
            state = system_state(self.uri) or [[], [], []]
            apis: dict[str, str] = {}
            for name in self.seen | {n for kind in state for _, nodes in kind for n in nodes}:
                code, _, api = m.lookupNode(CALLER_ID, name)
                if code == 1:
                    apis[name] = api
            pubs, subs, srvs = state
            for topic, nodes in pubs:
                for n in nodes:
                    m.unregisterPublisher(n, topic, apis.get(n, ""))
            for topic, nodes in subs:
                for n in nodes:
                    m.unregisterSubscriber(n, topic, apis.get(n, ""))
            for srv, nodes in srvs:
                code, _, srv_api = m.lookupService(CALLER_ID, srv)
                for n in nodes:
                    m.unregisterService(n, srv, srv_api if code == 1 else "")
            code, _, names = m.getParamNames(CALLER_ID)
            params = list(names) if code == 1 else []
            # diagnostic_updater's ~diagnostic_period, of a node or of a nodelet (its manager subscribes under the
            # nodelet's name, a namespace of its topics): unset, so not among params
            periods = {f"{ns}/diagnostic_period" for ns in self.namespaces | graph_namespaces(state) | set(apis)}
            for name, api in apis.items():   # what rospy's get_param_cached and roscpp's getParamCached left
                if m.lookupNode(CALLER_ID, name)[0] == 1:   # one request per node: a trial has ~200 parameters
                    batch = xmlrpc.client.MultiCall(m)
                    for key in {*params, *CACHED_UNSET_PARAMS, *periods}:
                        batch.unsubscribeParam(name, api, key)
                    batch()
            code, _, tree = m.getParam(CALLER_ID, "/")
            for key in (tree if code == 1 and isinstance(tree, dict) else {}):
                m.deleteParam(CALLER_ID, "/" + key)
            left = []
            state = system_state(self.uri)
            if state is None:
                return "the master does not answer"
            if any(state):
                left.append(f"registrations {state}")
            known = sorted(n for n in apis if m.lookupNode(CALLER_ID, n)[0] == 1)
            if known:
                left.append(f"nodes still known {known}")
            code, _, names = m.getParamNames(CALLER_ID)
            if code != 1 or names:
                left.append(f"parameters {names}")
            return "; ".join(left)
        except (OSError, xmlrpc.client.Error) as exc:
            return f"cleaning failed ({exc})"
        finally:
            self.seen, self.namespaces = set(), set()

    def close(self) -> None:
        if self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, signal.SIGTERM)
                self.proc.wait(5.0)
            except ProcessLookupError:
                pass
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()


_MASTERS: dict[int, ReusedMaster] = {}   # runner thread ident -> its master
_MASTERS_LOCK = threading.Lock()


def thread_master() -> ReusedMaster:
    """This thread's reused master: started on first use, replaced when it died."""
    key = threading.get_ident()
    with _MASTERS_LOCK:
        master = _MASTERS.get(key)
    if master is not None and not master.alive():
        LOG.warning("the reused ROS master on port %d died; starting another", master.port)
        master.close()
        master = None
    if master is None:
        import tempfile
        for attempt in range(PORT_ATTEMPTS):   # free_port() can only pick a port that is free now
            try:
                master = ReusedMaster(Path(tempfile.gettempdir()) / f"nanuk_master_{os.getpid()}_{key}")
                break
            except MasterError as exc:
                if attempt == PORT_ATTEMPTS - 1:
                    raise
                LOG.warning("%s; trying another port", exc)
        with _MASTERS_LOCK:
            _MASTERS[key] = master
    return master


def drop_thread_master(reason: str) -> None:
    """Stop this thread's reused master (the next trial starts a fresh one)."""
    with _MASTERS_LOCK:
        master = _MASTERS.pop(threading.get_ident(), None)
    if master is not None:
        LOG.warning("the reused ROS master on port %d is not clean after a trial (%s); the next trial gets a "
                    "fresh one", master.port, reason)
        master.close()


def close_masters() -> None:
    """Stop every reused master of this process (at exit, and when a worker closes)."""
    with _MASTERS_LOCK:
        masters = list(_MASTERS.values())
        _MASTERS.clear()
    for master in masters:
        master.close()


atexit.register(close_masters)


RECORDER_POLL_S = 0.05   # how often the launch is checked while the recorder runs (wall s)


MASTER_WATCH_S = 2.0     # how often a reused master's graph is noted while the recorder runs (wall s)


def _wait_recorder(rec: subprocess.Popen, launch: subprocess.Popen, timeout_s: float,
                   master: ReusedMaster | None = None) -> tuple[int, str]:
    """Wait for the recorder; stop it early when the launch dies (a required node crashed). With a reused
    master, its graph's nodes are noted every MASTER_WATCH_S."""
    t_end = time.monotonic() + timeout_s
    next_watch = time.monotonic()
    while time.monotonic() < t_end:
        if master is not None and time.monotonic() >= next_watch:
            master.watch()
            next_watch = time.monotonic() + MASTER_WATCH_S
        rc = rec.poll()
        if rc is not None:
            return rc, ""
        if launch.poll() is not None:
            time.sleep(2.0)   # let the recorder see the last events
            if rec.poll() is None:
                rec.kill()
                rec.wait()
                return -1, f"the launch exited ({launch.returncode}) before the trial ended"
        try:
            rec.wait(RECORDER_POLL_S)   # returns as soon as the recorder exits
        except subprocess.TimeoutExpired:
            pass
    rec.kill()
    rec.wait()
    return -1, f"no result within {timeout_s:.0f} s (wall)"


@functools.lru_cache(maxsize=4)
def _package_path(package: str) -> str:
    """`rospack find PACKAGE` (once per process: a `rospack` run per trial was part of its start-up)."""
    return subprocess.run(["rospack", "find", package], capture_output=True, text=True, check=True).stdout.strip()


@functools.lru_cache(maxsize=8)
def node_command(package: str, executable: str) -> tuple[str, ...]:
    """The command that runs a package's executable: the file rosrun would run (roslib's lookup, the same
    order: the devel space first), found once per process; `rosrun` itself ran a catkin_find process per trial."""
    try:
        import roslib.packages
        found = roslib.packages.find_node(package, executable)
    except Exception:  # noqa: BLE001 - roslib missing or the package not found: rosrun reports it
        found = []
    return (found[0],) if found else ("rosrun", package, executable)


def launch_declares(arg: str) -> bool:
    """Whether the installed sim_stack.launch declares <arg name="ARG">: roslaunch rejects unknown args."""
    try:
        return f'name="{arg}"' in (Path(_package_path(LAUNCH_PACKAGE)) / "launch" / "sim_stack.launch").read_text()
    except (OSError, subprocess.CalledProcessError):
        return False


def trial_env(trial_dir: Path, port: int) -> dict:
    """A trial's environment: its own master on loopback, logs and ROS_HOME in the trial folder, the owner tag."""
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_IP="127.0.0.1",
               ROS_LOG_DIR=str(trial_dir / "ros_log"), ROS_HOME=str(trial_dir / "ros_home"), PYTHONUNBUFFERED="1",
               ROSCONSOLE_STDOUT_LINE_BUFFERED="1")   # C++ nodes' log lines reach launch.log even if killed
    env.pop("ROS_HOSTNAME", None)   # it would take precedence over ROS_IP
    env[OWNER_ENV] = process_tag()
    return env


def launch_command(spec: TrialSpec, terrain, tif: Path | None, port: int, rp: RunParams,
                   launch_file: str = "sim_stack.launch", goal: tuple[float, float] | None = None) -> list[str]:
    """roslaunch of a trial: LAUNCH_PACKAGE's launch_file (sim_stack.launch, or a launch file that includes it
    and declares the same args) on the trial's terrain, start and goal (the terrain's, unless `goal` is given)."""
    sx, sy, syaw = terrain.start
    gx, gy = terrain.goal if goal is None else goal
    world = [f"terrain:=file:{tif}"] if tif is not None else [f"terrain:={spec.terrain}",
                                                              f"course_length_m:={rp.course.course_length_m}"]
    cmd = ["roslaunch", "--port", str(port), "--screen", LAUNCH_PACKAGE, launch_file,
           *world, f"seed:={spec.seed}", f"method:={spec.method}",
           f"real_time_factor:={rp.real_time_factor}", f"linear_speed:={rp.linear_speed}",
           f"start_x:={sx}", f"start_y:={sy}", f"start_yaw:={syaw}",
           f"goal_x:={gx}", f"goal_y:={gy}", "gui:=false", "rviz:=false"]
    if spec.terrain.startswith("bundle:"):   # the global path comes from the DEM planner on that bundle
        cmd += ["planner:=dem", f"bundle:={spec.terrain[7:]}"]
    cmd.append("wait_for_recorder:=true")   # the simulator's clock starts once trial_recorder listens
    if rp.local_planner_config:
        cmd.append(f"local_planner_config:={rp.local_planner_config}")
    if rp.gnss_preset:
        if not launch_declares("gnss_preset"):
            raise ValueError("gnss_preset asked for, but this workspace's sim_stack.launch has no gnss_preset arg")
        cmd.append(f"gnss_preset:={rp.gnss_preset}")
    if launch_declares("odometry"):
        cmd.append(f"odometry:={spec.odometry}")
    elif spec.odometry != DEFAULT_ODOMETRY:
        raise ValueError(f"odometry {spec.odometry!r} asked for, but this workspace's sim_stack.launch has no "
                         "odometry arg; rebuild the workspace with simulated odometry (scripts/setup)")
    return cmd


# What a person replaying a trial in RViz or rqt_bag needs (regexes, whole names). The clouds come
# throttled, under bag/ (rosbag play remaps them back, README "Replaying a trial"); the fused method's local_map
# (2 Hz) is the live map, which a replay of the throttled clouds does not rebuild exactly.
BAG_TOPICS = ["/odom", "/tf", "/tf_static", "/global_path", "/local_path", "/cmd_vel", "/corrector/.*",
              "/ground_plane", "/adjuster/status", "/sim/events", "/sim/start", "/sim/goal", "/ground_truth/odom",
              "/terrain_cloud", "/terrain_hazards", "/diagnostics", "/local_map", "/local_map/hazards", "/bag/.*"]
BAG_CLOUDS = ["points", "obstacle_points", "ground_points"]


def _wait_param(master_uri: str, name: str, timeout_s: float, poll_s: float = 0.5) -> bool:
    """Wait until the master answers and has parameter NAME (roslaunch sets them before it starts nodes)."""
    master = xmlrpc.client.ServerProxy(master_uri)
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        try:
            if master.hasParam("/evaluate", name)[2]:
                return True
        except OSError:
            pass
        time.sleep(poll_s)
    return False


def start_bag(trial_dir: Path, env: dict, rp: RunParams) -> list[subprocess.Popen]:
    """rosbag record of BAG_TOPICS into trial_dir/trial.bag, and the scan throttle feeding it (on the clouds'
    stamps; started once /use_sim_time is set). Each in a session of its own, for stop_bag's SIGINT."""
    if not _wait_param(env["ROS_MASTER_URI"], "/use_sim_time", rp.startup_timeout_s):
        LOG.warning("no /use_sim_time on %s: recording anyway", env["ROS_MASTER_URI"])
    with open(trial_dir / "bag.log", "w") as log:
        # one throttle for the three: the same scans on each topic (a ground / obstacle pair shares its stamp)
        procs = [subprocess.Popen(["rosrun", "nanuk_evaluation", "scan_throttle", "--rate-hz", str(rp.bag_cloud_rate_hz),
                                   "--prefix", "bag", *BAG_CLOUDS, "__name:=bag_scan_throttle"], stdout=log,
                                  stderr=subprocess.STDOUT, env=env, start_new_session=True)]
        procs.append(subprocess.Popen(["rosbag", "record", "--lz4", "-O", str(trial_dir / "trial.bag"),
                                       "-e", "|".join(BAG_TOPICS)],
                                      stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True))
    return procs


def stop_bag(procs: list[subprocess.Popen], trial_dir: Path) -> None:
    """SIGINT rosbag record so it writes the index and renames trial.bag.active to trial.bag."""
    for p in reversed(procs):   # the recorder first, while the throttles still run
        try:
            os.killpg(p.pid, signal.SIGINT)
            p.wait(20.0)
        except ProcessLookupError:
            pass
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
    if (trial_dir / "trial.bag.active").exists():
        LOG.warning("%s/trial.bag.active was not closed; `rosbag reindex` it to open it", trial_dir)


# What roslaunch prints when the free port it was given was taken before its master bound it: another
# process's XML-RPC server answered in its place (free_port() can only pick a port that is free now).
PORT_TAKEN = ("is not supported", "Address already in use")
PORT_ATTEMPTS = 3   # a trial whose master lost its port is started again on another one, this often


def run_trial(spec: TrialSpec, trial_dir: Path, rp: RunParams) -> dict:
    """Run one trial with the real stack; return its row (metrics or the failure and its log)."""
    trial_dir.mkdir(parents=True, exist_ok=True)
    terrain = trial_terrain(spec, rp.course)
    # a tiled world (nanuk_sim.tiles, a bundle route too big for one raster) is not written: the simulator
    # makes the same tiles from the bundle, the seed and the course (a pure function of them)
    tif = None if getattr(terrain, "tiled", False) else write_terrain_tif(terrain, trial_dir / "terrain.tif")
    for attempt in range(PORT_ATTEMPTS):
        row = _run_once(spec, trial_dir, rp, terrain, tif)
        log = (trial_dir / "launch.log").read_text(errors="replace") if (trial_dir / "launch.log").exists() else ""
        if row.get("status") == "ok" or not any(m in log for m in PORT_TAKEN):
            return row
        LOG.warning("trial %s: its ROS master's port was taken by another process; starting it again on "
                    "another port (attempt %d of %d)", spec.key, attempt + 2, PORT_ATTEMPTS)
    return row


def recorder_command(rec_file: Path, time_limit_s: float, wall_timeout_s: float, *extra: str) -> list[str]:
    """trial_recorder writing rec_file, with its limits (sim s, wall s) and any further options."""
    return [*node_command(LAUNCH_PACKAGE, "trial_recorder"), "--out", str(rec_file), "--time-limit", str(time_limit_s),
            "--wall-timeout", str(wall_timeout_s), *extra]


def _run_once(spec: TrialSpec, trial_dir: Path, rp: RunParams, terrain, tif: Path | None) -> dict:
    """One start of a trial's launch and recorder (run_launch), scored."""
    rec_file = trial_dir / "recording.npz"
    row = run_launch(spec, trial_dir, rp, lambda port: launch_command(spec, terrain, tif, port, rp),
                     recorder_command(rec_file, rp.time_limit_s, rp.wall_timeout_s))
    if row.get("status") == "error":
        return row
    return {**row, **score_recording(rec_file, terrain, rp)}


def run_launch(spec: TrialSpec, trial_dir: Path, rp: RunParams, launch_cmd_of: Callable[[int], list[str]],
               rec_cmd: list[str], companion: Callable[[dict], Callable[[], None]] | None = None,
               wall_timeout_s: float | None = None) -> dict:
    """One start of a launch (launch_cmd_of(port): its command) and the recorder (rec_cmd, writing
    trial_dir/recording.npz), on this thread's reused master (reuse_master_enabled) or on a fresh master port of
    its own; the row without the scores (status error when the recording is missing). companion(env), when
    given, is called once the recorder runs (e.g. a mission's client) and returns a function called before the
    launch is stopped."""
    master = thread_master() if reuse_master_enabled(rp) else None
    port = master.port if master is not None else free_port()
    env = trial_env(trial_dir, port)
    launch_cmd = launch_cmd_of(port)
    rec_file = trial_dir / "recording.npz"
    t_wall = time.monotonic()
    row: dict = {"key": spec.key, "terrain": spec.terrain, "seed": spec.seed, "method": spec.method,
                 "odometry": spec.odometry, "host": socket.gethostname()}
    if rp.gnss_preset:
        row["gnss_preset"] = rp.gnss_preset
    with open(trial_dir / "launch.log", "w") as log, open(trial_dir / "recorder.log", "w") as rlog:
        launch = subprocess.Popen(launch_cmd, stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True)
        bag: list[subprocess.Popen] = []
        stop_companion = None
        try:
            if master is not None:   # rospy reads /use_sim_time once, in init_node: not before roslaunch set it
                _wait_param(env["ROS_MASTER_URI"], "/use_sim_time", rp.startup_timeout_s, poll_s=0.05)
            rec = subprocess.Popen(rec_cmd, stdout=rlog, stderr=subprocess.STDOUT, env=env)
            if spec.record_bag:
                bag = start_bag(trial_dir, env, rp)
            stop_companion = companion(env) if companion is not None else None
            rec_rc, why = _wait_recorder(rec, launch, (wall_timeout_s or rp.wall_timeout_s) + rp.startup_timeout_s,
                                         master)
        finally:
            launch_rc = launch.poll()
            if stop_companion is not None:
                stop_companion()
            stop_bag(bag, trial_dir)
            if master is not None:
                master.watch()
            stop_launch(launch, env, keep=master.pid if master is not None else None, orderly=False)
            if master is not None:
                left = master.clean()
                master.trials += 1
                if left:
                    drop_thread_master(left)
    row["wall_time_s"] = time.monotonic() - t_wall
    if rec_rc != 0 or not rec_file.exists():
        row.update(status="error", error=f"{why or 'recorder exit ' + str(rec_rc)} (launch exit {launch_rc}); "
                                         f"see {trial_dir}/launch.log and recorder.log")
    return row


def score_recording(rec_file: Path, terrain, rp: RunParams) -> dict:
    """Metrics of a recorded trial (nanuk_evaluation.metrics), plus what the report plots need."""
    rec = np.load(rec_file, allow_pickle=False)
    poses = rec["poses"]
    if len(poses) < 2:
        return {"status": "error", "error": "no ground-truth poses were recorded"}
    if poses[0, 0] > rp.metrics.max_first_pose_s:
        # The drive before it is not in the recording: scored, it would miss any hazard entered then.
        return {"status": "error", "error": f"the recording starts at sim time {poses[0, 0]:.1f} s, after the "
                                            f"vehicle started (limit {rp.metrics.max_first_pose_s} s): the recorder "
                                            "joined late; rerun the trial"}
    traj = Trajectory(t=poses[:, 0], x=poses[:, 1], y=poses[:, 2], yaw=poses[:, 3], tilt=poses[:, 4])
    reference = rec["path"] if len(rec["path"]) >= 2 else np.array([terrain.start[:2], terrain.goal])
    events = json.loads(str(rec["events"]))
    m = evaluate_trial(terrain, traj, reference, events, rp.time_limit_s, rp.metrics, str(rec["end_reason"]),
                       **mover_inputs(rec))
    states = rec["states"]
    override_share = float(np.mean(states[:, 1] > 0)) if len(states) else 0.0
    loc = localisation_error(rec["loc"] if "loc" in rec.files else np.zeros((0, 5)))
    return {"status": "ok", "end_reason": str(rec["end_reason"]), **m.as_dict(),
            "override_share": override_share, "events": [e["type"] for e in events], **loc}


def load_rows(jsonl: Path) -> list[dict]:
    """Finished trials of an output folder (one JSON object per line; a torn last line is ignored)."""
    rows = []
    if jsonl.exists():
        for line in jsonl.read_text().splitlines():
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError:
                LOG.warning("ignoring a torn line in %s", jsonl)
    return rows


def append_row(jsonl: Path, row: dict) -> None:
    """Append one finished trial (flushed and fsynced: a crash loses at most the trial under way)."""
    with open(jsonl, "a") as f:
        f.write(json.dumps(row, default=float) + "\n")
        f.flush()
        os.fsync(f.fileno())

