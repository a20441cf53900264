"""Exclusive campaign leases: one live run per campaign and store file.

A lease is one row of the ``campaign_leases`` table (campaign, token, owner pid, host, since,
heartbeat), taken inside the store's ``BEGIN IMMEDIATE`` write transaction, so two processes
can never both hold it. The holder refreshes ``heartbeat`` with every result it writes for the
campaign, and a background thread refreshes it every ``timeout_s / 5`` (at most every minute)
while the lease is held, so long evaluations do not let it go stale.

A lease held by another token is *live* unless it is stale: its owner runs on this host and
its pid is gone (or a zombie), or its heartbeat is older than ``timeout_s``. A stale lease is
taken over; a live one is refused with `CampaignLeaseError`, which
names the owner.
"""
from __future__ import annotations

import datetime as _dt
import os
import socket
import sqlite3
import threading
import time

from frbenv.infra.errors import CampaignLeaseError

__all__ = ["LEASE_SCHEMA", "acquire", "holder", "pid_alive", "release", "touch"]

LEASE_SCHEMA = """
CREATE TABLE IF NOT EXISTS campaign_leases (
    campaign      TEXT PRIMARY KEY,
    token         TEXT NOT NULL,
    pid           INTEGER NOT NULL,
    host          TEXT NOT NULL,
    since         TEXT NOT NULL,
    heartbeat     REAL NOT NULL
)"""


def pid_alive(pid: int) -> bool:
    """Whether process ``pid`` runs on this host (a zombie counts as gone)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:          # exists, owned by another user
        return True
    except OSError:
        return False
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except (OSError, IndexError):
        return True


def _iso(epoch_s: float) -> str:
    return _dt.datetime.fromtimestamp(epoch_s, _dt.timezone.utc).isoformat(
        timespec="seconds").replace("+00:00", "Z")


def holder(db: sqlite3.Connection, campaign: str) -> dict | None:
    """The lease row of ``campaign`` as a dict (``heartbeat`` as epoch seconds), or None."""
    row = db.execute("SELECT token, pid, host, since, heartbeat FROM campaign_leases "
                     "WHERE campaign = ?", (campaign,)).fetchone()
    if row is None:
        return None
    token, pid, host, since, beat = row
    return {"token": token, "pid": int(pid), "host": host, "since": since, "heartbeat": float(beat)}


def _stale(owner: dict, timeout_s: float, now: float) -> str | None:
    """Why the lease of ``owner`` is stale, or None when it is live."""
    if owner["host"] == socket.gethostname() and not pid_alive(owner["pid"]):
        return f"its owner pid {owner['pid']} on {owner['host']} is gone"
    if now - owner["heartbeat"] > timeout_s:
        return f"no heartbeat for {now - owner['heartbeat']:.0f} s (> {timeout_s:g} s)"
    return None


def acquire(db: sqlite3.Connection, campaign: str, token: str, *, timeout_s: float,
            path: str) -> dict | None:
    """Take the lease of ``campaign`` for ``token`` (inside the caller's write transaction).

    Returns the previous owner taken over from (a dict with ``reason``), or None.

    Raises
    ------
    CampaignLeaseError
        When another live run holds it.
    """
    now = time.time()
    owner = holder(db, campaign)
    previous = None
    if owner is not None and owner["token"] != token:
        reason = _stale(owner, timeout_s, now)
        if reason is None:
            shown = {k: v for k, v in owner.items() if k != "token"}
            shown["heartbeat"] = _iso(owner["heartbeat"])
            raise CampaignLeaseError(
                f"campaign {campaign!r} in {path!r} is being run by pid {owner['pid']} on host "
                f"{owner['host']!r} since {owner['since']} (last heartbeat "
                f"{max(0.0, now - owner['heartbeat']):.0f} s ago): two runs of one campaign would "
                "mix their evaluations; wait for it to finish or stop it (a lease whose owner is "
                f"gone, or silent for {timeout_s:g} s, is taken over), or use another campaign name",
                path=path, campaign=campaign, owner=shown)
        previous = {**owner, "reason": reason}
    since = owner["since"] if owner is not None and owner["token"] == token else _iso(now)
    db.execute("INSERT OR REPLACE INTO campaign_leases (campaign, token, pid, host, since, "
               "heartbeat) VALUES (?, ?, ?, ?, ?, ?)",
               (campaign, token, os.getpid(), socket.gethostname(), since, now))
    return previous


def touch(db: sqlite3.Connection, campaign: str, token: str, *, path: str) -> None:
    """Refresh the heartbeat of a lease this token holds; raise if it was taken over."""
    updated = db.execute("UPDATE campaign_leases SET heartbeat = ? WHERE campaign = ? AND token = ?",
                         (time.time(), campaign, token)).rowcount
    if updated != 1:
        owner = holder(db, campaign)
        who = ("nobody" if owner is None else
               f"pid {owner['pid']} on host {owner['host']!r} since {owner['since']}")
        raise CampaignLeaseError(
            f"campaign {campaign!r} in {path!r}: this run lost its lease (now held by {who}), "
            "so it stops rather than mix its evaluations with another run's",
            path=path, campaign=campaign, owner=owner)


def release(db: sqlite3.Connection, campaign: str, token: str) -> None:
    """Give up the lease ``token`` holds on ``campaign`` (nothing if it holds none)."""
    db.execute("DELETE FROM campaign_leases WHERE campaign = ? AND token = ?", (campaign, token))


class Heartbeat:
    """Daemon thread refreshing every lease of ``token`` in ``path`` every ``interval_s``,
    through its own short-lived connection (never the store's, never its lock)."""

    def __init__(self, path: str, token: str, interval_s: float):
        self.path, self.token, self.interval_s = path, token, float(interval_s)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="frbenv-store-heartbeat",
                                        daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.wait(self.interval_s):
            try:
                db = sqlite3.connect(self.path, timeout=5.0, isolation_level=None)
                try:
                    db.execute("UPDATE campaign_leases SET heartbeat = ? WHERE token = ?",
                               (time.time(), self.token))
                finally:
                    db.close()
            except sqlite3.Error:
                pass                     # busy or gone: the next beat tries again

    def stop(self) -> None:
        self._stop.set()
