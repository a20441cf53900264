"""The evaluation store's file: its schema, the checks made before anything is written to a
file, and the creation (or completion) of the tables.

`check_file` reads a file through a read-only connection and refuses, with
`StoreError`, what is not a usable store: not SQLite, another
application's SQLite file, a newer schema version, damaged (``PRAGMA quick_check``, a file
shorter than its header says) or read-only (file or directory). A refused file is left byte for
byte as it was.
"""
from __future__ import annotations

import os
import sqlite3
from pathlib import Path
from typing import Any, Callable

from frbenv.infra.errors import StoreError
from frbenv.infra.lease import LEASE_SCHEMA

__all__ = ["SCHEMA_VERSION", "check_file", "create_schema"]

SCHEMA_VERSION = 1

TABLES = ("evaluations", "campaigns", "campaign_evaluations")

SCHEMA = """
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
""" + LEASE_SCHEMA + ";\n"

SQLITE_MAGIC = b"SQLite format 3\x00"


def is_busy(exc: sqlite3.Error) -> bool:
    text = str(exc).lower()
    return "locked" in text or "busy" in text


def is_readonly(exc: sqlite3.Error) -> bool:
    text = str(exc).lower()
    return "readonly" in text or "read-only" in text or "unable to open" in text


def refuse(path: str, what: str) -> StoreError:
    return StoreError(f"store {path!r} {what}", path=path)


def damaged(path: str, detail: str) -> StoreError:
    return refuse(path, f"is damaged ({detail}); it was not opened and nothing was written to it: "
                        "restore it from a backup, or delete it (with its -wal and -shm files) to "
                        "start an empty store")


def read_only(path: str) -> StoreError:
    file, parent = Path(path), Path(path).resolve().parent
    if file.exists() and not os.access(file, os.W_OK):
        return refuse(path, "is read-only (no write permission, an immutable file or a read-only "
                            "file system), and a store is written to even to resume it: make it "
                            "writable or work on a writable copy")
    return refuse(path, f"is in a directory that cannot be written to ({str(parent)!r}): SQLite "
                        f"creates {file.name}-wal and {file.name}-shm beside the file; use a "
                        "writable directory (or a writable copy of the store)")


def _check_header(path: str, file: Path) -> None:
    with open(file, "rb") as f:
        head = f.read(100)
    if not head:
        return
    if not head.startswith(SQLITE_MAGIC):
        raise refuse(path, f"is not an SQLite file (it begins {head[:16]!r}); it was left "
                           "untouched: pass the path of an evaluation store, or a new path to "
                           "create one")
    if len(head) < 100:
        raise damaged(path, f"{len(head)} bytes, shorter than an SQLite header")
    page = int.from_bytes(head[16:18], "big")
    page = 65536 if page == 1 else page
    pages = int.from_bytes(head[28:32], "big")
    size = file.stat().st_size
    if head[24:28] == head[92:96] and pages and size < page * pages:    # header's size is valid
        raise damaged(path, f"truncated: {size} bytes, its header counts {pages} pages of "
                            f"{page} bytes")


def check_file(path: str, *, timeout_s: float, retry: Callable[[Callable[[], Any]], Any]) -> None:
    """Refuse a file that is not a usable store (module docstring), writing nothing.

    A missing or empty file passes (a new store). ``retry(action)`` retries on busy.
    """
    file = Path(path)
    if file.exists():
        if not file.is_file():
            raise refuse(path, "is not a regular file")
        _check_header(path, file)
    if (file.exists() and not os.access(file, os.W_OK)) or not os.access(file.resolve().parent, os.W_OK):
        raise read_only(path)
    if not file.exists() or file.stat().st_size == 0:
        return
    # read-only connection: reading cannot roll back, checkpoint or convert anything. On a WAL
    # file it creates -wal/-shm beside it: those it created are removed again if it is refused.
    created = [Path(path + s) for s in ("-wal", "-shm") if not os.path.exists(path + s)]
    try:
        _inspect(path, file, timeout_s, retry)
    except StoreError:
        for side in created:
            try:
                side.unlink()
            except OSError:
                pass
        raise


def _inspect(path: str, file: Path, timeout_s: float, retry: Callable[[Callable[[], Any]], Any]) -> None:
    db = sqlite3.connect(file.resolve().as_uri() + "?mode=ro", uri=True, timeout=min(timeout_s, 10.0),
                         isolation_level=None, check_same_thread=False)
    try:
        problems = retry(lambda: db.execute("PRAGMA quick_check(5)").fetchall())
        if [tuple(row) for row in problems] != [("ok",)]:
            raise damaged(path, "PRAGMA quick_check: " + "; ".join(str(row[0]) for row in problems))
        tables = {row[0] for row in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        version = db.execute("PRAGMA user_version").fetchone()[0]
    except sqlite3.DatabaseError as exc:
        if isinstance(exc, sqlite3.OperationalError) and is_busy(exc):
            raise
        if is_readonly(exc):
            raise read_only(path) from exc
        if "not a database" in str(exc):
            raise refuse(path, f"is not an SQLite evaluation store ({exc}); it was left untouched") from exc
        raise damaged(path, f"SQLite: {exc}") from exc
    finally:
        db.close()
    if tables and not set(TABLES) <= tables:
        shown = ", ".join(sorted(tables)[:8]) + (", ..." if len(tables) > 8 else "")
        raise refuse(path, f"is an SQLite file with other tables ({shown}), not an evaluation store; "
                           "it was left untouched: pass the path of an evaluation store, or a new path")
    if version > SCHEMA_VERSION:
        raise refuse(path, f"has schema version {version}, newer than this frbenv's ({SCHEMA_VERSION}): "
                           "it was written by a newer frbenv; upgrade frbenv to use it (it was left "
                           "untouched)")
    if tables and version < 1:
        raise refuse(path, "has the tables of an evaluation store but no schema version; it was left "
                           "untouched: it was not written by frbenv")


def create_schema(db: sqlite3.Connection, path: str) -> None:
    """Create the tables of a new store, or the lease table of a version-1 store without it."""
    def has_leases() -> bool:
        return db.execute("SELECT count(*) FROM sqlite_master WHERE type = 'table' AND "
                          "name = 'campaign_leases'").fetchone()[0] > 0
    version = db.execute("PRAGMA user_version").fetchone()[0]
    if version == SCHEMA_VERSION and has_leases():
        return
    if version > SCHEMA_VERSION:
        raise refuse(path, f"has schema version {version}, newer than this frbenv's "
                           f"({SCHEMA_VERSION}); upgrade frbenv")
    db.execute("BEGIN IMMEDIATE")
    try:
        version = db.execute("PRAGMA user_version").fetchone()[0]
        if version == 0:
            if db.execute("SELECT count(*) FROM sqlite_master").fetchone()[0]:
                raise refuse(path, "is an SQLite file with other tables, not an evaluation store")
            # statement by statement: executescript() would COMMIT our transaction
            for statement in SCHEMA.split(";"):
                if statement.strip():
                    db.execute(statement)
            db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
        elif version == SCHEMA_VERSION and not has_leases():     # written before the leases
            db.execute(LEASE_SCHEMA)
        db.execute("COMMIT")
    except BaseException:
        if db.in_transaction:
            db.execute("ROLLBACK")
        raise
