"""A private single-node Slurm for the tests.

Its own munged (own key and socket), slurmctld and slurmd, on free ports, with every state file, log,
socket and key under one scratch folder: it touches nothing of the machine's, and two test runs on
one machine do not meet. ``SLURM_CONF`` points the Slurm commands (and the launcher) at it.

It needs root and the Debian packages (``.ci/slurm.sh`` installs them). Where it cannot start, the
tests that use it skip with the reason, unless ``WCSPH_TEST_REQUIRE_SLURM=1`` (set by CI) makes
that a failure.
"""
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

import pytest

REQUIRE = "WCSPH_TEST_REQUIRE_SLURM"
DAEMONS = ("munged", "mungekey", "slurmctld", "slurmd", "sbatch", "squeue", "sinfo", "scontrol",
           "sacct", "scancel")

# CPUs=8 whatever the machine has (config_overrides): the tests' fake solver mostly sleeps, and a
# job waiting out its time limit must not hold back the others on a 2-core machine. KillWait=2:
# a cancelled or timed-out job is SIGKILLed 2 s after SIGTERM. MinJobAge=300 keeps finished jobs
# in the controller for the whole run; accounting (sacct --completion) is tested directly.
# 127.0.0.1: a fresh CI machine need not resolve its own host name.
CONF = """\
ClusterName=wcsphtest
SlurmctldHost={host}(127.0.0.1)
SlurmctldPort={ctld_port}
SlurmdPort={d_port}
SlurmUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={base}/munge/munge.socket
StateSaveLocation={base}/state/ctld
SlurmdSpoolDir={base}/state/d
SlurmctldPidFile={base}/state/slurmctld.pid
SlurmdPidFile={base}/state/slurmd.pid
SlurmctldLogFile={base}/log/slurmctld.log
SlurmdLogFile={base}/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SlurmdParameters=config_overrides
MpiDefault=none
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc={base}/log/jobcomp.txt
MinJobAge=300
KillWait=2
OverTimeLimit=0
NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} State=UNKNOWN
PartitionName=debug Nodes={host} Default=YES MaxTime=INFINITE State=UP
"""


class SlurmUnavailable(RuntimeError):
    pass


class SlurmCluster:
    def __init__(self, base: Path, cpus: int = 8):
        self.base = Path(base)
        self.cpus = cpus
        self.host = socket.gethostname().split(".")[0]
        self.conf = self.base / "etc" / "slurm.conf"
        self.pid_files = [self.base / "state" / "slurmd.pid", self.base / "state" / "slurmctld.pid",
                          self.base / "munge" / "munged.pid"]  # stopped in this order

    @property
    def env(self) -> dict[str, str]:
        return {"SLURM_CONF": str(self.conf)}

    def start(self) -> "SlurmCluster":
        _check_can_run()
        for folder in ("etc", "state/ctld", "state/d", "log", "munge", "key"):
            (self.base / folder).mkdir(parents=True, exist_ok=True)
        try:
            self._start_munge()
            self._write_conf()
            self._daemon(["slurmctld", "-f", str(self.conf)], self.pid_files[1])
            self._daemon(["slurmd", "-f", str(self.conf)], self.pid_files[0])
            self._wait_idle()
        except BaseException:
            self.stop()
            raise
        return self

    def stop(self) -> None:
        """Cancel what is left, then stop the daemons by the pids in their pid files."""
        if self.pid_files[1].exists():
            self._cancel_all()
        for pid_file in self.pid_files:
            _stop_pid(pid_file)

    def run(self, *argv: str) -> str:
        done = subprocess.run(argv, capture_output=True, text=True, timeout=30,
                              env=os.environ | self.env)
        if done.returncode != 0:
            raise SlurmUnavailable(f"{' '.join(argv)}: {done.stderr.strip()}")
        return done.stdout

    def job_pids(self, slurm_id: str) -> list[int]:
        """The pids slurmd tracks for the job (``scontrol listpids``)."""
        out = self.run("scontrol", "listpids", slurm_id)
        return [int(line.split()[0]) for line in out.splitlines()[1:] if line.split()[:1] != ["-1"]]

    def resume_if_drained(self) -> None:
        """slurm.md saw a cancelled step hang in COMPLETING once in four tries and drain the node;
        a test after that would wait forever for a CPU."""
        if self.run("sinfo", "-h", "-R", "-o", "%n").strip():
            self.run("scontrol", "update", f"nodename={self.host}", "state=resume")

    def log_tail(self, lines: int = 15) -> str:
        parts = []
        for name in ("slurmctld.log", "slurmd.log"):
            path = self.base / "log" / name
            text = path.read_text(errors="replace").splitlines()[-lines:] if path.exists() else []
            parts.append(f"--- {name}\n" + "\n".join(text))
        return "\n".join(parts)

    # --- internals -----------------------------------------------------------------------------

    def _start_munge(self) -> None:
        key = self.base / "key" / "munge.key"
        self.base.joinpath("key").chmod(0o700)
        self.base.joinpath("munge").chmod(0o755)  # munged wants its socket's folder open to all
        _call(["mungekey", "--create", f"--keyfile={key}"])
        munge = self.base / "munge"
        self._daemon(["munged", f"--socket={munge}/munge.socket", f"--key-file={key}",
                      f"--log-file={munge}/munged.log", f"--pid-file={munge}/munged.pid",
                      f"--seed-file={munge}/munged.seed"], self.pid_files[2])

    def _write_conf(self) -> None:
        ctld_port, d_port = _free_port(), _free_port()
        self.conf.write_text(CONF.format(host=self.host, base=self.base, cpus=self.cpus,
                                         ctld_port=ctld_port, d_port=d_port))

    def _daemon(self, argv: list[str], pid_file: Path) -> None:
        """Start a daemon that forks into the background and writes its pid file."""
        _call(argv)
        deadline = time.monotonic() + 10
        while not _read_pid(pid_file):
            if time.monotonic() > deadline:
                raise SlurmUnavailable(f"{argv[0]} wrote no pid file\n{self.log_tail()}")
            time.sleep(0.05)

    def _wait_idle(self, timeout: float = 20) -> None:
        deadline = time.monotonic() + timeout
        state = ""
        while time.monotonic() < deadline:
            try:
                state = self.run("sinfo", "-h", "-o", "%T").strip()
            except SlurmUnavailable as exc:
                state = str(exc)
            if state == "idle":
                return
            time.sleep(0.1)
        raise SlurmUnavailable(f"the node did not become idle ({state})\n{self.log_tail()}")

    def _cancel_all(self) -> None:
        try:
            ids = self.run("squeue", "-h", "-o", "%i").split()
            if ids:
                self.run("scancel", *ids)
            deadline = time.monotonic() + 10  # KillWait, and a margin
            while self.run("squeue", "-h", "-o", "%i").split() and time.monotonic() < deadline:
                time.sleep(0.2)
        except (SlurmUnavailable, subprocess.TimeoutExpired):
            pass  # the controller is gone already: the daemons' stop ends what is left


@contextmanager
def running_cluster():
    """A started cluster in a fresh scratch folder, with SLURM_CONF set for this process (and what
    it starts); removed afterwards. Skips the test (fails it, under WCSPH_TEST_REQUIRE_SLURM=1)
    when Slurm cannot start here."""
    # Not under pytest's tmp_path: munged refuses a socket below a folder closed to others, and
    # pytest's /tmp/pytest-of-USER is.
    base = Path(tempfile.mkdtemp(prefix="wcsph-slurm-"))
    base.chmod(0o755)
    try:
        cluster = SlurmCluster(base).start()
    except SlurmUnavailable as exc:
        shutil.rmtree(base, ignore_errors=True)
        if os.environ.get(REQUIRE) == "1":
            pytest.fail(f"{REQUIRE}=1, but a test Slurm cannot start: {exc}")
        pytest.skip(f"no test Slurm: {exc}")
    old = os.environ.get("SLURM_CONF")
    os.environ["SLURM_CONF"] = str(cluster.conf)
    try:
        yield cluster
    finally:
        cluster.stop()
        if old is None:
            os.environ.pop("SLURM_CONF", None)
        else:
            os.environ["SLURM_CONF"] = old
        shutil.rmtree(base, ignore_errors=True)


def _check_can_run() -> None:
    if os.geteuid() != 0:
        raise SlurmUnavailable("slurmctld and slurmd run as root here, and this is not root")
    missing = [name for name in DAEMONS if shutil.which(name) is None]
    if missing:
        raise SlurmUnavailable(f"not installed: {', '.join(missing)} (run .ci/slurm.sh as root)")


def _call(argv: list[str]) -> None:
    done = subprocess.run(argv, capture_output=True, text=True, timeout=30, stdin=subprocess.DEVNULL)
    if done.returncode != 0:
        raise SlurmUnavailable(f"{' '.join(argv)} failed: {(done.stderr or done.stdout).strip()}")


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("", 0))
        return sock.getsockname()[1]


def _read_pid(pid_file: Path) -> int | None:
    try:
        return int(pid_file.read_text().strip())
    except (OSError, ValueError):
        return None


def _stop_pid(pid_file: Path, timeout: float = 10) -> None:
    """SIGTERM the daemon named by its pid file, SIGKILL if it is still there after ``timeout``."""
    pid = _read_pid(pid_file)
    if pid is None:
        return
    for sig, wait in ((signal.SIGTERM, timeout), (signal.SIGKILL, 5)):
        try:
            os.kill(pid, sig)
        except ProcessLookupError:
            return
        deadline = time.monotonic() + wait
        while time.monotonic() < deadline:
            if not Path(f"/proc/{pid}").exists() or _is_zombie(pid):
                return
            time.sleep(0.05)


def _is_zombie(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] in ("Z", "X")
    except (OSError, IndexError):
        return True
