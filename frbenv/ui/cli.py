"""``frb ui``: argument parsing and validation; Dash is imported only when the command runs."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["register", "check_args", "LOCAL_HOSTS", "DEFAULT_PORT"]

#: Hosts that keep the server on this machine (no warning).
LOCAL_HOSTS = ("127.0.0.1", "localhost", "::1")
DEFAULT_PORT = 8765


def register(subparsers) -> None:
    """Add the ``ui`` subcommand (no Dash import here)."""
    p = subparsers.add_parser(
        "ui", help="local web interface: design, linear maps, run-ups, nonlinear tools, campaigns ([ui] extra)",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=(
            "Serve the frbenv web interface (Dash) and open it in a browser. It serves on 127.0.0.1 only "
            "(this machine) unless --host says otherwise (another address makes it reachable from the network; "
            "a warning is printed). Every request needs the random token of this launch: open the printed URL "
            "(http://127.0.0.1:PORT/?token=...); the page keeps it in a cookie. Long jobs (maps, run-ups, nonlinear "
            "maps, bifurcation diagrams) run in background worker processes; every result goes into the "
            "evaluation store (--store) as it arrives. Stop it with Ctrl-C or SIGTERM (exit code 0). "
            "Needs the [ui] extra: pip install -e '.[ui]'. Details: docs/ui.md."))
    p.add_argument("design", nargs="?", default=None,
                   help="design TOML file (default: the embedded baseline turbocharger)")
    p.add_argument("--store", default="frb-ui.db", metavar="S.db",
                   help="evaluation store (SQLite; created if absent; default frb-ui.db)")
    p.add_argument("--port", type=int, default=DEFAULT_PORT, help=f"TCP port (default {DEFAULT_PORT}; 0: any free port)")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to bind (default 127.0.0.1, localhost only; anything else, e.g. 0.0.0.0, is "
                        "reachable from the network, still behind the token, over plain HTTP; prints a warning)")
    p.add_argument("--no-browser", dest="browser", action="store_false", help="do not open a browser")
    p.add_argument("--workers", type=int, default=2, help="background worker processes (default 2)")
    p.add_argument("--work-dir", default=None,
                   help="folder for run-up NPZ files and exports (default: S.db's name + '-files' beside it)")
    p.set_defaults(func=cmd_ui)


def check_args(args) -> dict:
    """Validate the arguments before anything starts; raises InputError/DesignError/StoreError.

    Returns {"design_path", "store_path", "port", "host", "workers", "work_dir", "browser", "local"}.
    """
    from frbenv.model.checks import integer
    from frbenv.model.design import load_design
    from frbenv.model.errors import InputError
    port = integer(args.port, "--port", low=0, high=65535)
    workers = integer(args.workers, "--workers", low=1, high=64)
    host = str(args.host).strip()
    if not host or any(c.isspace() for c in host):
        raise InputError(f"--host must be an address or host name, got {args.host!r}")
    if args.design is not None:
        load_design(args.design)          # a bad design file fails here: DesignError names the field
    store = Path(args.store)
    if store.is_dir():
        raise InputError(f"--store {args.store}: is a folder, not a store file")
    if not store.resolve().parent.is_dir():
        raise InputError(f"--store {args.store}: folder {store.resolve().parent} does not exist")
    from frbenv.infra.store import EvaluationStore
    EvaluationStore(store).close()         # refuses a file that is not a usable store (StoreError)
    work = Path(args.work_dir) if args.work_dir else store.with_name(store.stem + "-files")
    if work.exists() and not work.is_dir():
        raise InputError(f"--work-dir {work}: exists and is not a folder")
    return {"design_path": None if args.design is None else str(Path(args.design).resolve()),
            "store_path": str(store.resolve()), "port": port, "host": host, "workers": workers,
            "work_dir": str(work.resolve()), "browser": bool(args.browser), "local": host in LOCAL_HOSTS}


def cmd_ui(args) -> int:
    """Run the server until Ctrl-C or SIGTERM (exit code 0)."""
    from frbenv.model.errors import InputError
    cfg = check_args(args)
    import importlib.util
    if importlib.util.find_spec("dash") is None:
        raise InputError("frb ui needs the [ui] extra (Dash): pip install -e '.[ui]'") from None
    if not cfg["local"]:
        print(f"WARNING: frb ui binds {cfg['host']}: it is reachable from the network. Anyone who has the "
              "printed URL's token can use the interface, run jobs and write files in its folders, and the "
              "connection is plain HTTP (not encrypted: the token can be read on the way). Use the default "
              "127.0.0.1 unless you mean it.", file=sys.stderr, flush=True)
    from frbenv.ui.server import serve
    return serve(**cfg)
