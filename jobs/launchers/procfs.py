"""What /proc says about a process: is it still the one we started, and which processes belong to a
job. Linux only, like the rest of the local launcher.

A job's processes are found by the ``WCSPH_JOB_ID`` variable the launcher puts in their environment:
mpiexec's proxy and ranks each call setsid, so they leave the launcher's process group, but every
one of them inherits the environment.
"""
from __future__ import annotations

import os

TAG = "WCSPH_JOB_ID"


def stat_fields(pid: int) -> list[str] | None:
    """Fields 3.. of /proc/PID/stat (state, ppid, pgrp, ...), or None if there is no such process."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            text = fh.read().decode("ascii", "replace")
    except OSError:
        return None
    return text[text.rfind(")") + 2:].split()  # the command name may hold spaces and parentheses


def start_time(pid: int) -> int | None:
    """Start time in clock ticks since boot (field 22), or None if gone or a zombie."""
    fields = stat_fields(pid)
    if fields is None or fields[0] in ("Z", "X"):
        return None
    return int(fields[19])


def is_alive(pid: int | None, started: int | None) -> bool:
    """The process ``pid`` started at ``started`` still runs (and its pid was not reused)."""
    if pid is None or started is None:
        return False
    return start_time(pid) == started


def job_pids(job_id: str) -> list[int]:
    """Live processes carrying ``WCSPH_JOB_ID=job_id`` (not zombies, not this process)."""
    needle = f"{TAG}={job_id}".encode()
    found = []
    for name in os.listdir("/proc"):
        if not name.isdigit() or int(name) == os.getpid():
            continue
        try:
            with open(f"/proc/{name}/environ", "rb") as fh:
                environ = fh.read()
        except OSError:  # gone, or another user's
            continue
        if needle in environ.split(b"\0") and start_time(int(name)) is not None:
            found.append(int(name))
    return found
