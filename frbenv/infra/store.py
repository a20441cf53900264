"""Persistent evaluation store: every evaluation of every campaign in one SQLite file.

An *evaluation* is one call of an analysis on one design at one fidelity with given
settings (a linear stability point, a nonlinear run-up, ...). The store keeps each one,
keyed by `evaluation_key`, with its metrics, timings, artefact
paths, code version, wall time, host and pid, so that identical evaluations are never
computed twice and an interrupted campaign resumes where it stopped. What identifies an
evaluation (JSON conversion, keys) is in `frbenv.infra.keys`; the records read back
are in `frbenv.infra.records` (all re-exported here).

Usage
-----
>>> from frbenv.infra.store import EvaluationStore
>>> with EvaluationStore("evals.sqlite") as store:                    # doctest: +SKIP
...     metrics = store.evaluate({"inner": 1.2, "outer": 1.1}, "linear",
...                              {"speed_rpm": 220_000},
...                              lambda: {"min_logdec": 0.31}, campaign="map-1")
...     store.count(), store.records(campaign="map-1")[0].cost_s

Safety
------
Opening a store checks the file before anything is written to it, through a read-only
connection: a file that is not SQLite, an SQLite file of another application, a store of a
newer schema version, a damaged file (``PRAGMA quick_check``: truncated, overwritten pages)
and a read-only file or directory are refused with `StoreError`
naming the file and what to do; such a file is left byte for byte as it was.

`EvaluationStore.start_campaign` takes the campaign's exclusive lease
(`frbenv.infra.lease`): a second live run of the same campaign, in any process, is
refused with `CampaignLeaseError` naming the owner; the lease of a
run that died (its pid gone on this host, or no heartbeat for ``lease_timeout_s``) is taken
over. It is held until `release_campaign` or `close`.

Concurrency
-----------
The file is opened in WAL mode with a busy timeout, every write is one short
``BEGIN IMMEDIATE`` transaction, and ``database is locked``/``busy`` errors are retried
with jittered back-off until ``timeout_s``. Many processes on one host may open and write
the same file at once. WAL needs shared memory, so do not share one file between hosts
over NFS: on a cluster let the client process (the one running
`frbenv.infra.campaign.run_campaign`) be the only writer. Commits use
``synchronous=NORMAL``: a killed process (SIGKILL) loses nothing committed; a power cut
may lose the last transactions.

Keys identify *what* is computed (design, fidelity, settings), not the code that computes
it; the code version is recorded with every evaluation. When the physics changes in a way
that changes results, put a model version into ``settings`` or start a new file.

Schema version 1 (``PRAGMA user_version``). The ``campaign_leases`` table is an addition
that version-1 readers ignore; it is created when a version-1 store without it is opened.
"""
from __future__ import annotations

import json
import math
import os
import random
import socket
import sqlite3
import threading
import time
import uuid
from pathlib import Path
from typing import Any, Callable, Iterable

from frbenv.infra import lease as _lease
from frbenv.infra import schema as _schema
from frbenv.infra.errors import CampaignLeaseError, StoreError
from frbenv.infra.keys import canonical_json as _canonical_json
from frbenv.infra.keys import check_fidelity as _check_fidelity
from frbenv.infra.keys import check_settings as _check_settings
from frbenv.infra.keys import code_version, design_hash, evaluation_key
from frbenv.infra.keys import identify as _identify
from frbenv.infra.keys import json_dump as _dump
from frbenv.infra.keys import roundtrip as _roundtrip
from frbenv.infra.keys import to_jsonable
from frbenv.infra.keys import utc_now as _now
from frbenv.infra.records import CampaignInfo, Outcome, Record
from frbenv.infra.schema import SCHEMA_VERSION  # noqa: F401  (re-exported)
from frbenv.infra.schema import is_busy as _is_busy
from frbenv.infra.schema import is_readonly as _is_readonly

__all__ = [
    "CampaignInfo",
    "CampaignLeaseError",
    "EvaluationStore",
    "Outcome",
    "Record",
    "StoreError",
    "code_version",
    "design_hash",
    "evaluation_key",
    "to_jsonable",
]

_JITTER = random.Random()     # retry back-off jitter; leaves the global random state alone

_EVAL_COLUMNS = ("key, design_hash, fidelity, design_json, settings_json, code_version, "
                 "metrics_json, timings_json, artefacts_json, cost_s, created_at, host, pid")


class EvaluationStore:
    """All evaluations of any number of campaigns, in one SQLite file.

    Parameters
    ----------
    path : str or os.PathLike
        Database file; created (with its tables) if absent. Its directory must exist.
    timeout_s : float
        How long a write waits for other writers before giving up, s.
    lease_timeout_s : float
        A campaign lease whose heartbeat is older than this is stale and taken over, s
        (module docstring); its holder refreshes it far more often.

    Raises
    ------
    frbenv.infra.errors.StoreError
        For a file that is not an evaluation store, damaged, of a newer schema version, or
        read-only (the message names the file and what to do); nothing is written to it.
    FileNotFoundError
        When the directory does not exist.

    Notes
    -----
    Safe to open from many processes on one host at once (WAL, busy timeout, retries).
    An instance may be used from several threads; after ``fork`` the child transparently
    opens its own connection. Use as a context manager or call `close`.
    """

    def __init__(self, path: str | os.PathLike, *, timeout_s: float = 60.0,
                 lease_timeout_s: float = 300.0):
        if not isinstance(path, (str, os.PathLike)):
            raise TypeError(f"path must be a str or os.PathLike, got {type(path).__name__}")
        if not (isinstance(timeout_s, (int, float)) and timeout_s > 0):
            raise ValueError(f"timeout_s must be a number > 0, got {timeout_s!r}")
        if not (isinstance(lease_timeout_s, (int, float)) and lease_timeout_s > 0):
            raise ValueError(f"lease_timeout_s must be a number > 0, got {lease_timeout_s!r}")
        self._path = os.fspath(path)
        if self._path != ":memory:":
            parent = Path(self._path).resolve().parent
            if not parent.is_dir():
                raise FileNotFoundError(f"store path {self._path!r}: directory {str(parent)!r} "
                                        "does not exist")
            if os.path.exists(self._path) and not os.path.isfile(self._path):
                raise StoreError(f"store {self._path!r} is not a regular file (a directory, device or other "
                                 "special file): give the path of an SQLite store file", path=self._path)
        self._timeout_s = float(timeout_s)
        self._lease_timeout_s = float(lease_timeout_s)
        self._lock = threading.RLock()
        self._db: sqlite3.Connection | None = None
        self._inherited: list[sqlite3.Connection] = []
        self._campaigns_seen: set[str] = set()
        self._token = uuid.uuid4().hex          # this object's identity as a lease holder
        self._leases: set[str] = set()
        self._lease_pid = os.getpid()
        self._heartbeat: _lease.Heartbeat | None = None
        self._pid = -1
        self._closed = False
        self._checked = False
        self.journal_mode = ""
        self._connection()           # open now: bad files fail here, not at first use

    # ------------------------------------------------------------------ connection
    @property
    def path(self) -> str:
        """The database file."""
        return self._path

    def _connection(self) -> sqlite3.Connection:
        if self._closed:
            raise ValueError(f"store {self._path!r} is closed")
        if self._db is not None and self._pid == os.getpid():
            return self._db
        # A connection must not cross fork: the child leaves the parent's alone (not even
        # closing it, so it stays referenced) and opens its own (SQLite docs, "How To
        # Corrupt An SQLite Database File" §2.6).
        if self._db is not None:
            self._inherited.append(self._db)
            self._db = None
        if not self._checked and self._path != ":memory:":
            _schema.check_file(self._path, timeout_s=self._timeout_s, retry=self._retry)
        try:
            db = sqlite3.connect(self._path, timeout=min(self._timeout_s, 10.0),
                                 isolation_level=None, check_same_thread=False)
        except sqlite3.DatabaseError as exc:         # e.g. /sys/x.db: the folder takes no new file
            raise StoreError(f"store {self._path!r} cannot be opened or created ({exc}): give a writable "
                             "path to a file in an existing folder", path=self._path) from exc
        try:
            self.journal_mode = self._retry(
                lambda: db.execute("PRAGMA journal_mode=WAL").fetchone()[0])
            db.execute("PRAGMA synchronous=NORMAL")
            self._retry(lambda: _schema.create_schema(db, self._path))
        except StoreError:
            db.close()
            raise
        except sqlite3.DatabaseError as exc:
            db.close()
            if isinstance(exc, sqlite3.OperationalError) and _is_busy(exc):
                raise
            if _is_readonly(exc):
                raise _schema.read_only(self._path) from exc
            raise _schema.refuse(self._path, f"is not a usable SQLite evaluation store: {exc}") from exc
        except BaseException:
            db.close()
            raise
        self._db, self._pid, self._checked = db, os.getpid(), True
        return db

    def _retry(self, action: Callable[[], Any]) -> Any:
        deadline = time.monotonic() + self._timeout_s
        delay = 0.005
        while True:
            try:
                return action()
            except sqlite3.OperationalError as exc:
                if not _is_busy(exc) or time.monotonic() > deadline:
                    raise
            time.sleep(delay * (0.5 + _JITTER.random()))
            delay = min(delay * 2.0, 0.5)

    def _write(self, action: Callable[[sqlite3.Connection], Any]) -> Any:
        def attempt():
            db = self._connection()
            db.execute("BEGIN IMMEDIATE")
            try:
                out = action(db)
                db.execute("COMMIT")
            except BaseException:
                if db.in_transaction:
                    db.execute("ROLLBACK")
                self._campaigns_seen.clear()      # what was inserted may be rolled back
                raise
            return out
        with self._lock:
            try:
                return self._retry(attempt)
            except sqlite3.OperationalError as exc:
                if _is_readonly(exc):
                    raise _schema.read_only(self._path) from exc
                raise

    def _read(self, sql: str, params: Iterable = ()) -> list[tuple]:
        with self._lock:
            return self._retry(lambda: self._connection().execute(sql, tuple(params)).fetchall())

    def close(self) -> None:
        """Release the campaign leases this object holds and close the connection (idempotent)."""
        with self._lock:
            if not self._closed and self._leases and self._lease_pid == os.getpid():
                try:
                    for name in sorted(self._leases):
                        self.release_campaign(name)
                except sqlite3.Error:
                    pass          # left to go stale: its pid is gone once this process ends
            if self._heartbeat is not None:
                self._heartbeat.stop()
                self._heartbeat = None
            if self._db is not None and self._pid == os.getpid():
                self._db.close()
            self._db, self._closed = None, True

    def __enter__(self) -> "EvaluationStore":
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"EvaluationStore({self._path!r})"

    # ------------------------------------------------------------------ evaluations
    @staticmethod
    def _record(row: tuple, item_index=None, seq=None) -> Record:
        (key, dhash, fidelity, design, settings, version, metrics, timings, artefacts,
         cost_s, created_at, host, pid) = row[:13]
        return Record(key=key, design_hash=dhash, fidelity=fidelity,
                      design=json.loads(design), settings=json.loads(settings),
                      code_version=version, metrics=json.loads(metrics),
                      timings=json.loads(timings), artefacts=json.loads(artefacts),
                      cost_s=cost_s, created_at=created_at, host=host, pid=pid,
                      item_index=item_index, seq=seq)

    def get(self, key: str) -> Record | None:
        """The evaluation stored under ``key``, or None."""
        if not isinstance(key, str):
            raise TypeError(f"key must be a str, got {type(key).__name__}")
        rows = self._read(f"SELECT {_EVAL_COLUMNS} FROM evaluations WHERE key = ?", (key,))
        return self._record(rows[0]) if rows else None

    def delete(self, key: str) -> bool:
        """Remove the evaluation stored under ``key`` (and its campaign links), e.g. when an
        artefact it points to is gone and must be recomputed. Returns whether it existed."""
        if not isinstance(key, str):
            raise TypeError(f"key must be a str, got {type(key).__name__}")

        def action(db):
            db.execute("DELETE FROM campaign_evaluations WHERE key = ?", (key,))
            return db.execute("DELETE FROM evaluations WHERE key = ?", (key,)).rowcount > 0
        return bool(self._write(action))

    def get_many(self, keys: Iterable[str]) -> dict[str, Record]:
        """The stored evaluations among ``keys``, as {key: Record} (absent keys left out)."""
        keys = list(dict.fromkeys(keys))
        found: dict[str, Record] = {}
        for start in range(0, len(keys), 500):           # SQLite parameter limit
            part = keys[start:start + 500]
            marks = ",".join("?" * len(part))
            for row in self._read(f"SELECT {_EVAL_COLUMNS} FROM evaluations "
                                  f"WHERE key IN ({marks})", part):
                found[row[0]] = self._record(row)
        return found

    def put(self, design: dict, fidelity: str, settings: dict | None, metrics: Any, *,
            cost_s: float | None = None, timings: dict | None = None,
            artefacts: dict | list | None = None, campaign: str | None = None,
            item_index: int | None = None, host: str | None = None,
            pid: int | None = None) -> str:
        """Store one evaluation and return its key.

        If the key is already stored the existing record is kept (first writer wins) and
        only the campaign link is added.

        Parameters
        ----------
        design, fidelity, settings
            As for `evaluation_key`.
        metrics : object
            JSON-able results; NaN/inf are stored as given.
        cost_s : float or None
            Wall time of the evaluation, s.
        timings : dict or None
            Named phase durations, s.
        artefacts : dict, list or None
            Paths of files the evaluation wrote.
        campaign : str or None
            Campaign to list the evaluation under (created if absent).
        item_index : int or None
            The item's position in the campaign's input.
        host, pid : str, int or None
            Process that computed it (default: this one).
        """
        key, dhash, design_json, settings_json = _identify(design, fidelity, settings)
        if cost_s is not None and not (isinstance(cost_s, (int, float))
                                       and math.isfinite(cost_s) and cost_s >= 0):
            raise ValueError(f"cost_s must be a finite number >= 0 or None, got {cost_s!r}")
        row = (key, dhash, fidelity, design_json, settings_json, code_version(),
               _dump(metrics, "metrics"), _dump(timings or {}, "timings"),
               _dump(artefacts if artefacts is not None else {}, "artefacts"),
               None if cost_s is None else float(cost_s), _now(),
               socket.gethostname() if host is None else str(host),
               os.getpid() if pid is None else int(pid))

        def action(db):
            db.execute(f"INSERT OR IGNORE INTO evaluations ({_EVAL_COLUMNS}) "
                       f"VALUES ({','.join('?' * 13)})", row)
            if campaign is not None:
                self._link(db, campaign, key, item_index)
        self._write(action)
        return key

    def evaluate(self, design: dict, fidelity: str, settings: dict | None,
                 fn: Callable[[], Any], *, campaign: str | None = None,
                 item_index: int | None = None) -> Any:
        """Stored metrics of this evaluation, computing and storing them on a miss.

        Parameters
        ----------
        design, fidelity, settings
            As for `evaluation_key`.
        fn : callable
            ``fn()`` computes the metrics (or an `Outcome`); called only on a miss,
            and its wall time is stored as ``cost_s``.
        campaign : str or None
            Campaign to list the evaluation under, hit or miss.
        item_index : int or None
            The item's position in the campaign's input.

        Returns
        -------
        object
            The metrics as stored (JSON round trip: tuples become lists, NumPy values
            Python values), identical on a hit and on a miss.
        """
        key = evaluation_key(design, fidelity, settings)
        found = self.get(key)
        if found is not None:
            if campaign is not None:
                self.add_to_campaign(campaign, key, item_index=item_index)
            return found.metrics
        start = time.perf_counter()
        out = fn()
        cost_s = time.perf_counter() - start
        outcome = out if isinstance(out, Outcome) else Outcome(out)
        self.put(design, fidelity, settings, outcome.metrics, cost_s=cost_s,
                 timings=outcome.timings, artefacts=outcome.artefacts, campaign=campaign,
                 item_index=item_index)
        return _roundtrip(outcome.metrics)

    def records(self, fidelity: str | None = None,
                campaign: str | None = None) -> list[Record]:
        """Stored evaluations, optionally of one fidelity and/or one campaign.

        Without ``campaign``: in the order they were stored. With ``campaign``: in the
        order the campaign completed them (``Record.seq`` 1, 2, ...), which is the order
        to replay when resuming; ``Record.item_index`` gives each one's input position.
        An unknown campaign has no records.
        """
        where, params = [], []
        if fidelity is not None:
            where.append("e.fidelity = ?")
            params.append(_check_fidelity(fidelity))
        columns = ", ".join(f"e.{c.strip()}" for c in _EVAL_COLUMNS.split(","))
        if campaign is None:
            sql = (f"SELECT {columns} FROM evaluations e "
                   f"{'WHERE ' + ' AND '.join(where) if where else ''} ORDER BY e.id")
            return [self._record(row) for row in self._read(sql, params)]
        where.insert(0, "c.campaign = ?")
        params.insert(0, self._check_name(campaign))
        sql = (f"SELECT {columns}, c.item_index, c.seq FROM campaign_evaluations c "
               f"JOIN evaluations e ON e.key = c.key WHERE {' AND '.join(where)} "
               "ORDER BY c.seq")
        return [self._record(row, row[13], row[14]) for row in self._read(sql, params)]

    def count(self, fidelity: str | None = None, campaign: str | None = None) -> int:
        """Number of stored evaluations (of one fidelity and/or campaign if given)."""
        where, params = [], []
        if fidelity is not None:
            where.append("e.fidelity = ?")
            params.append(_check_fidelity(fidelity))
        if campaign is None:
            sql = ("SELECT count(*) FROM evaluations e "
                   f"{'WHERE ' + ' AND '.join(where) if where else ''}")
        else:
            where.insert(0, "c.campaign = ?")
            params.insert(0, self._check_name(campaign))
            sql = ("SELECT count(*) FROM campaign_evaluations c JOIN evaluations e "
                   f"ON e.key = c.key WHERE {' AND '.join(where)}")
        return int(self._read(sql, params)[0][0])

    # ------------------------------------------------------------------ campaigns
    @staticmethod
    def _check_name(name: Any) -> str:
        if not isinstance(name, str) or not name:
            raise TypeError(f"campaign must be a non-empty str, got {name!r}")
        return name

    def _link(self, db: sqlite3.Connection, campaign: str, key: str,
              item_index: int | None) -> bool:
        self._check_name(campaign)
        if item_index is not None and not isinstance(item_index, int):
            raise TypeError(f"item_index must be an int or None, got {item_index!r}")
        if campaign in self._leases:                     # a result of our run: heartbeat
            _lease.touch(db, campaign, self._token, path=self._path)
        if campaign not in self._campaigns_seen:         # campaigns are never deleted
            db.execute("INSERT OR IGNORE INTO campaigns (name, method, settings_json, "
                       "started_at, code_version, host, pid) VALUES (?, '', '{}', ?, ?, ?, ?)",
                       (campaign, _now(), code_version(), socket.gethostname(), os.getpid()))
        cursor = db.execute(
            "INSERT OR IGNORE INTO campaign_evaluations (campaign, key, seq, item_index, "
            "linked_at) SELECT ?, ?, COALESCE(MAX(seq), 0) + 1, ?, ? "
            "FROM campaign_evaluations WHERE campaign = ?",
            (campaign, key, item_index, _now(), campaign))
        self._campaigns_seen.add(campaign)     # cleared by _write on rollback
        return cursor.rowcount == 1

    def add_to_campaign(self, campaign: str, key: str, *,
                        item_index: int | None = None) -> bool:
        """List the stored evaluation ``key`` under ``campaign``; False if already listed."""
        if self.get(key) is None:
            raise KeyError(f"no evaluation with key {key!r} in {self._path!r}")
        return self._write(lambda db: self._link(db, campaign, key, item_index))

    def start_campaign(self, name: str, *, method: str = "", settings: dict | None = None,
                       lease: bool = True) -> CampaignInfo:
        """Create campaign ``name``, or return it if it exists with the same method/settings,
        and (``lease``) take its exclusive lease for this store object.

        The lease is held until `release_campaign` or `close` and refreshed with
        every result written for the campaign; starting it again from the same object is a
        no-op. Evaluations may still be listed under any campaign without a lease
        (``put(..., campaign=...)``): the lease keeps two *runs* apart.

        Raises
        ------
        ValueError
            If ``name`` exists with a different method or settings (resuming a different
            campaign under the same name).
        frbenv.infra.errors.CampaignLeaseError
            If another live run holds the campaign's lease (the message names it).
        """
        self._check_name(name)
        if not isinstance(method, str):
            raise TypeError(f"method must be a str, got {type(method).__name__}")
        settings_json = _canonical_json(_check_settings(settings))

        def action(db):
            row = db.execute("SELECT method, settings_json FROM campaigns WHERE name = ?",
                             (name,)).fetchone()
            if row is not None:
                stored_settings = _canonical_json(json.loads(row[1]))
                if row[0] != method or stored_settings != settings_json:
                    raise ValueError(
                        f"campaign {name!r} in {self._path!r} was started with method "
                        f"{row[0]!r}, settings {stored_settings}; now method {method!r}, "
                        f"settings {settings_json}: use another name or the same settings")
            else:
                db.execute("INSERT INTO campaigns (name, method, settings_json, started_at, "
                           "code_version, host, pid) VALUES (?, ?, ?, ?, ?, ?, ?)",
                           (name, method, settings_json, _now(), code_version(),
                            socket.gethostname(), os.getpid()))
            if lease:
                _lease.acquire(db, name, self._token, timeout_s=self._lease_timeout_s,
                               path=self._path)
        with self._lock:
            self._write(action)
            if lease:
                self._leases.add(name)
                self._lease_pid = os.getpid()
                if self._heartbeat is None and self._path != ":memory:":
                    self._heartbeat = _lease.Heartbeat(
                        self._path, self._token, min(60.0, self._lease_timeout_s / 5.0))
        return self.campaign(name)

    def holds_lease(self, name: str) -> bool:
        """Whether this store object holds the lease of campaign ``name``."""
        return self._check_name(name) in self._leases

    def lease_holder(self, name: str) -> dict | None:
        """Who holds the lease of campaign ``name``: ``pid``, ``host``, ``since`` (ISO),
        ``heartbeat`` (epoch s), or None."""
        self._check_name(name)
        with self._lock:
            owner = self._retry(lambda: _lease.holder(self._connection(), name))
        if owner is not None:
            owner.pop("token")
        return owner

    def release_campaign(self, name: str) -> None:
        """Release the lease of campaign ``name`` if this object holds it (idempotent)."""
        self._check_name(name)
        with self._lock:
            if name not in self._leases:
                return
            self._write(lambda db: _lease.release(db, name, self._token))
            self._leases.discard(name)
            if not self._leases and self._heartbeat is not None:
                self._heartbeat.stop()
                self._heartbeat = None

    def campaign(self, name: str) -> CampaignInfo | None:
        """The campaign called ``name``, or None."""
        rows = self._read("SELECT name, method, settings_json, started_at, code_version, "
                          "host, pid FROM campaigns WHERE name = ?", (self._check_name(name),))
        if not rows:
            return None
        name, method, settings, started_at, version, host, pid = rows[0]
        return CampaignInfo(name, method, json.loads(settings), started_at, version, host, pid)

    def campaigns(self) -> list[CampaignInfo]:
        """All campaigns, in the order they were started."""
        rows = self._read("SELECT name FROM campaigns ORDER BY rowid")
        return [self.campaign(row[0]) for row in rows]
