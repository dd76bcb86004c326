"""No worker process outlives `plancc`: SIGINT (exit 130), SIGTERM (exit 143)
and the parent's death by SIGKILL each end every worker of the trial pool
within 2 s (plancc.sim.pool, plancc.cli.main)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def children(pid: int) -> list[int]:
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    return [int(x) for x in text.split()]


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def wait_for_workers(proc, n: int = 2, timeout: float = 60.0) -> list[int]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        kids = children(proc.pid)
        if len(kids) >= n:
            return kids
        assert proc.poll() is None, proc.stderr.read()
        time.sleep(0.1)
    raise AssertionError("the workers did not start")


def gone_within(pids, seconds: float = 2.0) -> list[int]:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if not any(alive(p) for p in pids):
            return []
        time.sleep(0.05)
    return [p for p in pids if alive(p)]


pytestmark = pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs Linux /proc")


def default_sigint():
    # a shell starts background jobs with SIGINT ignored, and a Python started
    # so keeps ignoring it: the child gets the default, as from a terminal
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def calibrating(tmp_path):
    env = {**os.environ, "PLANCC_CACHE_DIR": str(tmp_path / "cache")}
    return subprocess.Popen([sys.executable, "-m", "plancc", "compile", str(ROOT / "parts/triangle.json"),
                             "--jobs", "2", "--calib-trials", "4"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            preexec_fn=default_sigint)


@pytest.mark.parametrize("sig,code,line", [(signal.SIGTERM, 143, "plancc: terminated"),
                                           (signal.SIGINT, 130, "plancc: interrupted")])
def test_a_signal_ends_plancc_and_its_workers(tmp_path, sig, code, line):
    proc = calibrating(tmp_path)
    workers = wait_for_workers(proc)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == code
    assert err.strip().splitlines()[-1] == line and "Traceback" not in err
    assert gone_within(workers) == []


def test_workers_die_with_a_killed_parent(tmp_path):
    script = textwrap.dedent("""
        import time
        from plancc.sim.pool import TrialPool

        def slow(context, task):
            time.sleep(60)
            return task

        with TrialPool(slow, None, 2) as pool:
            list(pool.map(range(4)))
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    workers = wait_for_workers(proc)
    proc.kill()
    proc.wait(10)
    assert gone_within(workers) == []
