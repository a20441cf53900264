"""``frb ui`` against other web pages and slips: a real job manager whose worker is killed. No mocks."""
from __future__ import annotations

import os
import signal
import time


# -- the job manager: a killed worker, cancelling ------------------------------------------------

def test_a_worker_killed_during_a_job_is_followed_by_a_job_that_completes():
    from frbenv.ui.jobs import LOST, JobManager
    jm = JobManager(1)
    try:
        pid = jm.wait(jm.submit("pid", "worker pid", os.getpid), 120).result
        lost = jm.submit("sleep", "a long job", time.sleep, 120)
        later = jm.submit("pid", "a later job", os.getpid)
        deadline = time.monotonic() + 30
        while jm.get(lost).state != "running" and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.5)
        assert jm.get(lost).state == "running" and jm.get(later).state == "queued"
        os.kill(pid, signal.SIGKILL)
        job = jm.wait(lost, 60)
        assert job.state == "failed" and job.error == LOST and job.result is None
        done = jm.wait(later, 120)
        assert done.state == "done" and done.result != pid and jm.restarts == 1
        after = jm.wait(jm.submit("pid", "one more", os.getpid), 60)
        assert after.state == "done" and after.result == done.result
    finally:
        jm.shutdown()


def test_a_job_can_be_cancelled(tmp_path):
    import sys
    from frbenv.ui.jobs import JobManager
    jm = JobManager(1)
    try:
        busy = jm.submit("sleep", "busy", time.sleep, 2)
        queued = jm.submit("pid", "queued", os.getpid)
        assert "cancelled" in jm.cancel(queued) and jm.get(queued).state == "cancelled"
        assert jm.get(queued).error == "cancelled"
        deadline = time.monotonic() + 30
        while jm.get(busy).state != "running" and time.monotonic() < deadline:
            time.sleep(0.05)
        assert "cannot be stopped" in jm.cancel(busy)
        assert jm.wait(busy, 60).state == "done"
        cmd = jm.launch("optimize", "a child command", [sys.executable, "-c", "import time; time.sleep(120)"])
        assert "stopping" in jm.cancel(cmd)
        job = jm.wait(cmd, 20)
        assert job.state == "cancelled" and job.process.returncode != 0
        assert "already cancelled" in jm.cancel(cmd) and jm.cancel("nope-1") == "no job 'nope-1'"
        assert jm.wait(jm.submit("pid", "after", os.getpid), 60).state == "done"
    finally:
        jm.shutdown()
