"""LiDAR scans in a worker process, so casting overlaps the physics steps (ROS-free).

A scan (~15 ms with Bullet's rayTestBatch, ~5 ms with Embree) was the simulator's largest cost, and
both casters hold the GIL while they cast: a thread would not overlap it. The worker owns its own ray
caster with the terrain mesh and its own Lidar, seeded like the in-process one, so a seed gives the
same points either way. One scan is in flight at a time: submit() the pose, go on stepping, collect() the points.
The worker is `python3 -m nanuk_sim.scan_worker FD` on one end of a socket pair (not multiprocessing's
spawn, which would re-run the node script that started it); it exits when the simulator goes away.
"""
from __future__ import annotations

import logging
import os
import socket
import subprocess
import sys
import traceback
from multiprocessing.connection import Connection

import numpy as np

from .lidar import Lidar, LidarParams, make_caster

LOG = logging.getLogger(__name__)


def _serve(conn: Connection) -> None:
    """Worker loop: ('params', LidarParams) first, then ('load', verts, tris, lo, hi, seed) |
    ('scan', pos, R[, boxes]) | ('close',)."""
    caster = None
    lidar = None
    params = LidarParams()
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):   # the simulator went away
            return
        try:
            if msg[0] == "params":
                params = msg[1]
                if caster is not None:
                    caster.close()
                caster = make_caster(params)
                conn.send(("ok", None))
            elif msg[0] == "load":
                _, verts, tris, lo, hi, seed = msg
                if caster is None:
                    caster = make_caster(params)
                caster.load(verts, tris)
                lidar = Lidar(params, np.random.default_rng(seed), caster)
                lidar.set_bounds(lo, hi)
                conn.send(("ok", None))
            elif msg[0] == "scan":
                if lidar is None:
                    raise RuntimeError("scan before load")
                conn.send(("ok", lidar.scan(msg[1], msg[2], msg[3] if len(msg) > 3 else ())))
            else:
                return
        except Exception:  # noqa: BLE001 -- reported to the simulator, which raises it
            conn.send(("error", traceback.format_exc()))


class ScanWorker:
    """The LiDAR of a Simulation, cast in a child process (a fresh interpreter: no pybullet state is forked)."""

    def __init__(self, params: LidarParams) -> None:
        ours, theirs = socket.socketpair()
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))   # import nanuk_sim as we do
        with theirs:
            self.proc = subprocess.Popen([sys.executable, "-m", "nanuk_sim.scan_worker", str(theirs.fileno())],
                                         pass_fds=(theirs.fileno(),), env=env, stdin=subprocess.DEVNULL)
        self.conn = Connection(ours.detach())
        self.pending = False
        self._send(("params", params))
        self._reply()

    def _send(self, msg) -> None:
        try:
            self.conn.send(msg)
        except OSError as exc:
            raise RuntimeError(f"LiDAR worker process died (exit code {self.proc.poll()})") from exc

    def _reply(self):
        try:
            status, value = self.conn.recv()
        except (EOFError, OSError) as exc:
            raise RuntimeError(f"LiDAR worker process died (exit code {self.proc.poll()})") from exc
        if status == "error":
            raise RuntimeError(f"LiDAR worker failed:\n{value}")
        return value

    def load(self, verts: np.ndarray, tris: np.ndarray, lo, hi, seed: int) -> None:
        """(Re)build the worker's ray world: terrain mesh, bounds (m) and noise seed; waits for it."""
        if self.pending:
            self.collect()
        self._send(("load", verts, tris, np.asarray(lo, float), np.asarray(hi, float), int(seed)))
        self._reply()

    def submit(self, pos: np.ndarray, R: np.ndarray, boxes=()) -> None:
        """Start a scan from base_link at pos (m) with rotation R (world), and the movers' boxes then
        (lidar.cast_boxes); one at a time."""
        if self.pending:
            raise RuntimeError("a scan is already in flight: collect() it first")
        self._send(("scan", np.asarray(pos, float), np.asarray(R, float), list(boxes)))
        self.pending = True

    def ready(self) -> bool:
        return self.pending and self.conn.poll()

    def collect(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The scan in flight (blocks until it is cast): points [n, 3] lidar frame, intensity, ring."""
        if not self.pending:
            raise RuntimeError("no scan in flight")
        self.pending = False
        return self._reply()

    def close(self) -> None:
        try:
            self.conn.send(("close",))
        except (OSError, ValueError):
            pass
        self.conn.close()
        try:
            self.proc.wait(timeout=2.0)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


if __name__ == "__main__":
    _serve(Connection(int(sys.argv[1])))
