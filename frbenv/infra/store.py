"""Persistent evaluation store: every evaluation of every campaign in one SQLite file.

An *evaluation* is one call of an analysis on one design at one fidelity with given
settings (a linear stability point, a nonlinear run-up, ...). The store keeps each one,
keyed by :func:`evaluation_key`, with its metrics, timings, artefact paths, code version,
wall time, host and pid, so that identical evaluations are never computed twice and an
interrupted campaign resumes where it stopped.

The store is generic: it never looks inside designs or metrics beyond converting them to
JSON (dicts with string keys, lists/tuples, str, int, float, bool, None, NumPy scalars and
arrays, dataclasses, paths).

Usage
-----
>>> from frbenv.infra.store import EvaluationStore
>>> with EvaluationStore("evals.sqlite") as store:                    # doctest: +SKIP
...     metrics = store.evaluate({"inner": 1.2, "outer": 1.1}, "linear",
...                              {"speed_rpm": 220_000},
...                              lambda: {"min_logdec": 0.31}, campaign="map-1")
...     store.count(), store.records(campaign="map-1")[0].cost_s

Concurrency
-----------
The file is opened in WAL mode with a busy timeout, every write is one short
``BEGIN IMMEDIATE`` transaction, and ``database is locked``/``busy`` errors are retried
with jittered back-off until ``timeout_s``. Many processes on one host may open and write
the same file at once. WAL needs shared memory, so do not share one file between hosts
over NFS: on a cluster let the client process (the one running
:func:`frbenv.infra.campaign.run_campaign`) be the only writer. Commits use
``synchronous=NORMAL``: a killed process (SIGKILL) loses nothing committed; a power cut
may lose the last transactions.

Keys identify *what* is computed (design, fidelity, settings), not the code that computes
it; the code version is recorded with every evaluation. When the physics changes in a way
that changes results, put a model version into ``settings`` or start a new file.
"""
from __future__ import annotations

import dataclasses
import datetime as _dt
import functools
import hashlib
import json
import math
import os
import random
import socket
import sqlite3
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any, Callable, Iterable

__all__ = [
    "CampaignInfo",
    "EvaluationStore",
    "Outcome",
    "Record",
    "code_version",
    "design_hash",
    "evaluation_key",
    "to_jsonable",
]

SCHEMA_VERSION = 1

_SCHEMA = """
CREATE TABLE IF NOT EXISTS evaluations (
    id            INTEGER PRIMARY KEY,
    key           TEXT NOT NULL UNIQUE,
    design_hash   TEXT NOT NULL,
    fidelity      TEXT NOT NULL,
    design_json   TEXT NOT NULL,
    settings_json TEXT NOT NULL,
    code_version  TEXT NOT NULL,
    metrics_json  TEXT NOT NULL,
    timings_json  TEXT NOT NULL,
    artefacts_json TEXT NOT NULL,
    cost_s        REAL,
    created_at    TEXT NOT NULL,
    host          TEXT NOT NULL,
    pid           INTEGER NOT NULL
);
CREATE INDEX IF NOT EXISTS evaluations_fidelity ON evaluations (fidelity);
CREATE INDEX IF NOT EXISTS evaluations_design ON evaluations (design_hash);
CREATE TABLE IF NOT EXISTS campaigns (
    name          TEXT PRIMARY KEY,
    method        TEXT NOT NULL,
    settings_json TEXT NOT NULL,
    started_at    TEXT NOT NULL,
    code_version  TEXT NOT NULL,
    host          TEXT NOT NULL,
    pid           INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS campaign_evaluations (
    campaign      TEXT NOT NULL REFERENCES campaigns (name),
    key           TEXT NOT NULL REFERENCES evaluations (key),
    seq           INTEGER NOT NULL,
    item_index    INTEGER,
    linked_at     TEXT NOT NULL,
    PRIMARY KEY (campaign, key)
);
CREATE UNIQUE INDEX IF NOT EXISTS campaign_order ON campaign_evaluations (campaign, seq);
"""

_JITTER = random.Random()     # retry back-off jitter; leaves the global random state alone

_EVAL_COLUMNS = ("key, design_hash, fidelity, design_json, settings_json, code_version, "
                 "metrics_json, timings_json, artefacts_json, cost_s, created_at, host, pid")


# --------------------------------------------------------------------------- JSON, keys

def to_jsonable(obj: Any, *, name: str = "value", finite: bool = False) -> Any:
    """Convert ``obj`` to plain JSON types, recursively.

    dict (string keys only) → dict; list/tuple → list; NumPy arrays → nested lists;
    NumPy scalars → Python scalars; dataclass instances → dict of their fields;
    ``os.PathLike`` → str; str, int, float, bool, None unchanged.

    Parameters
    ----------
    obj : object
        Value to convert.
    name : str
        How the value is named in error messages (``design``, ``metrics`` ...).
    finite : bool
        If true, NaN and ±inf raise ValueError and −0.0 becomes 0.0 (used for keys).

    Raises
    ------
    TypeError
        For a non-string dict key or a type with no JSON form; the message gives the path.
    ValueError
        For a non-finite float when ``finite`` is true.
    """
    return _convert(obj, name, finite)


def _convert(obj: Any, path: str, finite: bool) -> Any:
    if obj is None or isinstance(obj, (str, bool)):
        return obj
    if isinstance(obj, int):
        return int(obj)
    if isinstance(obj, float):
        value = float(obj)
        if finite:
            if not math.isfinite(value):
                raise ValueError(f"{path}: non-finite float {value!r} cannot identify an "
                                 "evaluation; use None or a string")
            if value == 0.0:
                value = 0.0            # −0.0 and 0.0 are one design
        return value
    if isinstance(obj, dict):
        out = {}
        for k, v in obj.items():
            if not isinstance(k, str):
                raise TypeError(f"{path}: dict keys must be str, got {type(k).__name__} "
                                f"{k!r}")
            out[k] = _convert(v, f"{path}[{k!r}]", finite)
        return out
    if isinstance(obj, (list, tuple)):
        return [_convert(v, f"{path}[{i}]", finite) for i, v in enumerate(obj)]
    np = sys.modules.get("numpy")
    if np is not None:
        if isinstance(obj, np.ndarray):
            return _convert(obj.tolist(), path, finite)
        if isinstance(obj, np.generic):
            return _convert(obj.item(), path, finite)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: _convert(getattr(obj, f.name), f"{path}.{f.name}", finite)
                for f in dataclasses.fields(obj)}
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    raise TypeError(f"{path}: {type(obj).__name__} {obj!r:.80} has no JSON form "
                    "(use dict, list, str, int, float, bool, None or NumPy values)")


def _canonical_json(obj: Any) -> str:
    # json writes floats with float.__repr__ (shortest round-trip form): 17 significant
    # digits where needed, so a change in the 12th digit changes the text.
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=False,
                      allow_nan=False)


def _sha256(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _check_fidelity(fidelity: Any) -> str:
    if not isinstance(fidelity, str) or not fidelity:
        raise TypeError(f"fidelity must be a non-empty str, got {fidelity!r}")
    return fidelity


def _check_design(design: Any) -> dict:
    if not (isinstance(design, dict)
            or (dataclasses.is_dataclass(design) and not isinstance(design, type))):
        raise TypeError(f"design must be a dict (or a dataclass instance), got "
                        f"{type(design).__name__}")
    return to_jsonable(design, name="design", finite=True)


def _check_settings(settings: Any) -> dict:
    if settings is None:
        return {}
    if not isinstance(settings, dict):
        raise TypeError(f"settings must be a dict or None, got {type(settings).__name__}")
    return to_jsonable(settings, name="settings", finite=True)


def design_hash(design: dict) -> str:
    """sha256 (hex) of the canonical JSON of ``design`` alone."""
    return _sha256(_canonical_json(_check_design(design)))


def evaluation_key(design: dict, fidelity: str, settings: dict | None) -> str:
    """Key of one evaluation: sha256 (hex) of the canonical JSON of design, fidelity, settings.

    Canonical JSON: sorted keys, no whitespace, floats written by ``repr`` (shortest
    round-trip digits), NumPy scalars/arrays converted to Python values, tuples as lists,
    −0.0 as 0.0. The key is the same in every process and on every platform, does not
    depend on dict order, and differs when any float differs in any digit. ``1`` and
    ``1.0`` are different keys (a cache miss, never a wrong hit).

    Parameters
    ----------
    design : dict
        What is evaluated (for frbenv: the design's fields or the clearance multipliers
        plus the design's name/hash). A dataclass instance is converted field by field.
    fidelity : str
        Which analysis, e.g. ``"linear"`` or ``"runup"``.
    settings : dict or None
        Everything else that changes the result (speed, grid, film model, tolerances).

    Returns
    -------
    str
        64 hexadecimal characters.

    Raises
    ------
    TypeError, ValueError
        For values with no JSON form and for NaN/inf, naming where they are.
    """
    return _identify(design, fidelity, settings)[0]


def _identify(design: Any, fidelity: Any, settings: Any) -> tuple[str, str, str, str]:
    """(key, design hash, canonical design JSON, canonical settings JSON)."""
    design, fidelity = _check_design(design), _check_fidelity(fidelity)
    settings = _check_settings(settings)
    key = _sha256(_canonical_json({"design": design, "fidelity": fidelity,
                                   "settings": settings}))
    design_json = _canonical_json(design)
    return key, _sha256(design_json), design_json, _canonical_json(settings)


# --------------------------------------------------------------------------- code version

@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """frbenv's version, plus ``git describe`` of the source tree when it is a checkout.

    ``frbenv.__version__`` if defined, else the installed distribution's version, else
    ``"unknown"``; e.g. ``"0.1.0+git:c1ecb97-dirty"``. Cached per process (one ``git``
    call, about 10 ms).
    """
    version = getattr(sys.modules.get("frbenv"), "__version__", None)
    if not version:
        try:
            from importlib.metadata import PackageNotFoundError, version as _version
            version = _version("frbenv")
        except PackageNotFoundError:
            version = "unknown"
    source = Path(__file__).resolve().parent.parent
    if (source / ".git").exists():
        try:
            done = subprocess.run(
                ["git", "-C", str(source), "describe", "--always", "--dirty", "--tags"],
                capture_output=True, text=True, timeout=5, check=False)
        except (OSError, subprocess.SubprocessError):
            done = None
        if done is not None and done.returncode == 0 and done.stdout.strip():
            version = f"{version}+git:{done.stdout.strip()}"
    return str(version)


# --------------------------------------------------------------------------- records


@dataclasses.dataclass(frozen=True)
class Outcome:
    """What an evaluated function may return instead of bare metrics.

    Attributes
    ----------
    metrics : object
        JSON-able results (usually a dict of floats), returned to the caller.
    timings : dict or None
        Named phase durations, s (e.g. ``{"equilibrium_s": 0.01, "eigen_s": 0.002}``).
    artefacts : dict or list or None
        Paths of files written by the evaluation (waterfalls, time series).
    """

    metrics: Any
    timings: dict | None = None
    artefacts: dict | list | None = None


@dataclasses.dataclass(frozen=True)
class Record:
    """One stored evaluation, as read back from the store.

    ``item_index`` and ``seq`` are set when the record was listed for a campaign:
    the item's position in the campaign's input and the order of completion (1, 2, ...).
    ``host`` and ``pid`` name the process that computed the evaluation.
    """

    key: str
    design_hash: str
    fidelity: str
    design: dict
    settings: dict
    code_version: str
    metrics: Any
    timings: dict
    artefacts: Any
    cost_s: float | None
    created_at: str
    host: str
    pid: int
    item_index: int | None = None
    seq: int | None = None


@dataclasses.dataclass(frozen=True)
class CampaignInfo:
    """A named campaign in a store: how it was started and with what settings."""

    name: str
    method: str
    settings: dict
    started_at: str
    code_version: str
    host: str
    pid: int


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="microseconds").replace(
        "+00:00", "Z")


def _dump(obj: Any, name: str) -> str:
    return json.dumps(to_jsonable(obj, name=name), separators=(",", ":"), allow_nan=True,
                      ensure_ascii=False)


def _roundtrip(obj: Any) -> Any:
    """``obj`` as the store gives it back (JSON round trip)."""
    return json.loads(_dump(obj, "metrics"))


def _is_busy(exc: sqlite3.OperationalError) -> bool:
    text = str(exc).lower()
    return "locked" in text or "busy" in text


class EvaluationStore:
    """All evaluations of any number of campaigns, in one SQLite file.

    Parameters
    ----------
    path : str or os.PathLike
        Database file; created (with its tables) if absent. Its directory must exist.
    timeout_s : float
        How long a write waits for other writers before giving up, s.

    Notes
    -----
    Safe to open from many processes on one host at once (WAL, busy timeout, retries).
    An instance may be used from several threads; after ``fork`` the child transparently
    opens its own connection. Use as a context manager or call :meth:`close`.
    """

    def __init__(self, path: str | os.PathLike, *, timeout_s: float = 60.0):
        if not isinstance(path, (str, os.PathLike)):
            raise TypeError(f"path must be a str or os.PathLike, got {type(path).__name__}")
        if not (isinstance(timeout_s, (int, float)) and timeout_s > 0):
            raise ValueError(f"timeout_s must be a number > 0, got {timeout_s!r}")
        self._path = os.fspath(path)
        if self._path != ":memory:":
            parent = Path(self._path).resolve().parent
            if not parent.is_dir():
                raise FileNotFoundError(f"store path {self._path!r}: directory {str(parent)!r} "
                                        "does not exist")
        self._timeout_s = float(timeout_s)
        self._lock = threading.RLock()
        self._db: sqlite3.Connection | None = None
        self._inherited: list[sqlite3.Connection] = []
        self._campaigns_seen: set[str] = set()
        self._pid = -1
        self._closed = False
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
        db = sqlite3.connect(self._path, timeout=min(self._timeout_s, 10.0),
                             isolation_level=None, check_same_thread=False)
        try:
            self.journal_mode = self._retry(
                lambda: db.execute("PRAGMA journal_mode=WAL").fetchone()[0])
            db.execute("PRAGMA synchronous=NORMAL")
            self._retry(lambda: self._create_schema(db))
        except sqlite3.DatabaseError as exc:
            db.close()
            if isinstance(exc, sqlite3.OperationalError) and _is_busy(exc):
                raise
            raise ValueError(f"store {self._path!r} is not a usable SQLite evaluation "
                             f"store: {exc}") from exc
        except BaseException:
            db.close()
            raise
        self._db, self._pid = db, os.getpid()
        return db

    def _create_schema(self, db: sqlite3.Connection) -> None:
        version = db.execute("PRAGMA user_version").fetchone()[0]
        if version == SCHEMA_VERSION:
            return
        if version > SCHEMA_VERSION:
            raise ValueError(f"store {self._path!r} has schema version {version}, newer than "
                             f"this frbenv ({SCHEMA_VERSION}); upgrade frbenv")
        db.execute("BEGIN IMMEDIATE")
        try:
            version = db.execute("PRAGMA user_version").fetchone()[0]
            if version == 0:
                tables = db.execute("SELECT count(*) FROM sqlite_master").fetchone()[0]
                if tables:
                    raise ValueError(f"store {self._path!r} is an SQLite file with other "
                                     "tables, not an evaluation store")
                # statement by statement: executescript() would COMMIT our transaction
                for statement in _SCHEMA.split(";"):
                    if statement.strip():
                        db.execute(statement)
                db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
            db.execute("COMMIT")
        except BaseException:
            if db.in_transaction:
                db.execute("ROLLBACK")
            raise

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
            return self._retry(attempt)

    def _read(self, sql: str, params: Iterable = ()) -> list[tuple]:
        with self._lock:
            return self._retry(lambda: self._connection().execute(sql, tuple(params)).fetchall())

    def close(self) -> None:
        """Close the connection (idempotent)."""
        with self._lock:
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
            As for :func:`evaluation_key`.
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
            As for :func:`evaluation_key`.
        fn : callable
            ``fn()`` computes the metrics (or an :class:`Outcome`); called only on a miss,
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

    def start_campaign(self, name: str, *, method: str = "",
                       settings: dict | None = None) -> CampaignInfo:
        """Create campaign ``name``, or return it if it exists with the same method/settings.

        Raises
        ------
        ValueError
            If ``name`` exists with a different method or settings (resuming a different
            campaign under the same name).
        """
        self._check_name(name)
        if not isinstance(method, str):
            raise TypeError(f"method must be a str, got {type(method).__name__}")
        settings_json = _canonical_json(_check_settings(settings))

        def action(db):
            db.execute("INSERT OR IGNORE INTO campaigns (name, method, settings_json, "
                       "started_at, code_version, host, pid) VALUES (?, ?, ?, ?, ?, ?, ?)",
                       (name, method, settings_json, _now(), code_version(),
                        socket.gethostname(), os.getpid()))
        self._write(action)
        info = self.campaign(name)
        stored_settings = _canonical_json(info.settings)
        if info.method != method or stored_settings != settings_json:
            raise ValueError(
                f"campaign {name!r} in {self._path!r} was started with method "
                f"{info.method!r}, settings {stored_settings}; now method {method!r}, "
                f"settings {settings_json}: use another name or the same settings")
        return info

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
