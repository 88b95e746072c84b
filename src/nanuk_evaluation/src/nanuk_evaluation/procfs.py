"""Processes of a trial, from /proc (ROS-free, stdlib only: trial_recorder imports it too): the processes whose
environment names a trial's ROS master, and the resident set size of one."""
from __future__ import annotations

import os
from pathlib import Path


def master_entries(master_uri: str) -> list[bytes]:
    """The environment entries naming a ROS master: roslaunch hands its nodes the URI with a trailing slash
    (http://127.0.0.1:PORT/), trial_env without."""
    uri = master_uri.rstrip("/")
    return [f"ROS_MASTER_URI={uri}".encode(), f"ROS_MASTER_URI={uri}/".encode()]


def environ_entries(pid_dir: Path) -> list[bytes]:
    try:
        return (pid_dir / "environ").read_bytes().split(b"\0")
    except OSError:   # gone, or another user's process
        return []


def pids() -> list[Path]:
    """/proc/PID of every process but this one."""
    return [d for d in Path("/proc").iterdir() if d.name.isdigit() and int(d.name) != os.getpid()]


def find_node(master_uri: str, executable: str) -> int | None:
    """The pid of the process on this ROS master whose command line holds `executable` (e.g. sim_node), or None."""
    wanted = set(master_entries(master_uri))
    for d in pids():
        try:
            cmdline = (d / "cmdline").read_bytes()
        except OSError:
            continue
        if executable.encode() in cmdline and wanted.intersection(environ_entries(d)):
            return int(d.name)
    return None


def rss_mb(pid: int) -> float | None:
    """VmRSS of a process (MB), None when it is gone."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return None
