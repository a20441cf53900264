"""``frb import-ross``: a rotor built with ROSS in a Python file, turned into a frbenv design file
(`frbenv.interop.ross.from_ross`; docs/ross.md).

``MODULE:FUNCTION`` names a Python module (a ``.py`` file or a dotted module name on the path) and a
function in it that returns a ``ross.Rotor``. The module is imported, so its code runs, and the
function is called with no arguments: name only code you trust. Nothing is unpickled (ROSS's saved
rotor files are not read either). The floating ring bearings come from ``--bearings FILE.toml``
(``[[bearing]]`` tables and ``[oil]`` of the design-file schema, docs/design-file.md), their nodes
from the tables or from ``--ring NAME=NODE``.
"""
from __future__ import annotations

import tomllib
from pathlib import Path

__all__ = ["register", "load_rotor_function", "read_bearings_file"]

#: top-level keys of a --bearings file (the design-file tables a ROSS rotor does not carry)
BEARINGS_FILE_KEYS = ("bearing", "oil", "unbalance", "stations", "name", "max_speed_rpm")

HELP = (
    "Turn a rotor built with ROSS (ross-rotordynamics, the frbenv[ross] extra) into a frbenv design file. "
    "MODULE:FUNCTION names a Python module - a .py file (path/to/rotors.py) or a dotted module name on the "
    "path (mypkg.rotors) - and a function in it that returns a ross.Rotor. frb IMPORTS AND RUNS that module "
    "and calls FUNCTION() with no arguments: its code runs with your permissions, so name only code you "
    "trust. Nothing is unpickled (ROSS's own saved rotor files are not read either). The shaft and disks come "
    "from the ROSS elements (uniform Timoshenko elements numbered from node 0), constant ROSS bearings become "
    "linear bearings, and the floating ring bearings come from --bearings FILE.toml: [[bearing]] tables (the "
    "design-file schema, each with its shaft node, or placed by --ring NAME=NODE) and [oil]; a ROSS bearing on "
    "such a node is replaced, with the ring point mass it links to. The written file runs with every other "
    "frb command (frb modal, map, runup, ...). See docs/ross.md.")


def register(subparsers) -> None:
    """Add the ``import-ross`` subcommand."""
    p = subparsers.add_parser("import-ross", help="a ROSS rotor (a Python function building it) -> a frbenv design file",
                              description=HELP)
    p.add_argument("target", metavar="MODULE:FUNCTION",
                   help="the Python module (a .py file or dotted name) that frb imports and runs, and the function "
                        "in it returning a ross.Rotor, e.g. examples/ross_rotor.py:build_rotor")
    p.add_argument("--out", required=True, metavar="FILE.toml", help="design file to write")
    p.add_argument("--bearings", default=None, metavar="FILE.toml",
                   help="[[bearing]] tables (floating ring, plain journal or linear; design-file schema) and [oil] "
                        "of the bearings that replace or add to the ROSS bearings; optional [[unbalance]], "
                        "[stations], name, max_speed_rpm")
    p.add_argument("--ring", action="append", default=[], metavar="NAME=NODE",
                   help="put the --bearings bearing NAME on shaft node NODE (repeatable; overrides its 'node')")
    p.add_argument("--name", default=None, help="design name (default: the --bearings file's, else the rotor's tag)")
    p.add_argument("--max-speed-rpm", type=float, default=None,
                   help="top speed, rpm (default: the --bearings file's, else the ROSS rotor's max_w)")
    p.add_argument("--overwrite", action="store_true", help="replace --out if it exists")
    p.set_defaults(func=cmd_import_ross)


def load_rotor_function(target: str):
    """The function named by ``MODULE:FUNCTION`` (``MODULE`` a .py file or a dotted module name):
    the module is imported, so its code runs. InputError naming ``MODULE:FUNCTION`` when it cannot be."""
    import importlib
    import importlib.util
    import sys

    from frbenv.model.errors import InputError
    text = str(target)
    module_name, sep, func_name = text.rpartition(":")
    if not sep or not module_name or not func_name.isidentifier():
        raise InputError(f"MODULE:FUNCTION must name a module and a function in it, e.g. "
                         f"examples/ross_rotor.py:build_rotor, got {text!r}")
    try:
        if module_name.endswith(".py") or "/" in module_name or "\\" in module_name:
            path = Path(module_name)
            if not path.is_file():
                raise InputError(f"MODULE:FUNCTION {text!r}: no Python file {module_name!r}")
            name = f"frb_import_ross_{path.stem}"
            spec = importlib.util.spec_from_file_location(name, path)
            if spec is None or spec.loader is None:
                raise InputError(f"MODULE:FUNCTION {text!r}: {module_name!r} is not a Python module")
            module = importlib.util.module_from_spec(spec)
            sys.modules[name] = module
            spec.loader.exec_module(module)
        else:
            if "" not in sys.path and str(Path.cwd()) not in sys.path:
                sys.path.insert(0, str(Path.cwd()))
            module = importlib.import_module(module_name)
    except InputError:
        raise
    except ModuleNotFoundError as exc:
        raise InputError(f"MODULE:FUNCTION {text!r}: no module {exc.name!r} ({exc})") from None
    except BaseException as exc:              # the user's module failed: say where, without a traceback
        if isinstance(exc, (KeyboardInterrupt, SystemExit)):
            raise
        raise InputError(f"MODULE:FUNCTION {text!r}: importing {module_name!r} raised {_where(exc)}") from None
    func = getattr(module, func_name, None)
    if not callable(func):
        raise InputError(f"MODULE:FUNCTION {text!r}: module {module_name!r} has no function {func_name!r}")
    return func


def _where(exc: BaseException) -> str:
    import traceback
    frames = traceback.extract_tb(exc.__traceback__)
    at = f" at {frames[-1].filename}:{frames[-1].lineno}" if frames else ""
    return f"{type(exc).__name__}: {exc}{at}"


def read_bearings_file(path: str | None, rings: list[str]) -> dict:
    """The tables of a ``--bearings`` file (TOML; keys of `BEARINGS_FILE_KEYS`), with the nodes
    of ``--ring NAME=NODE`` applied. InputError naming the option, file and key on bad input."""
    from frbenv.model.errors import InputError
    data: dict = {}
    if path is not None:
        p = Path(path)
        if not p.is_file():
            raise InputError(f"--bearings {path!r}: no such file")
        try:
            data = tomllib.loads(p.read_text(encoding="utf-8"))
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise InputError(f"--bearings {path!r}: not a TOML file ({exc})") from None
        unknown = sorted(set(data) - set(BEARINGS_FILE_KEYS))
        if unknown:
            raise InputError(f"--bearings {path!r}: unknown key(s) {unknown} (allowed: {', '.join(BEARINGS_FILE_KEYS)}; "
                             "the shaft and disks come from the ROSS rotor)")
        if not isinstance(data.get("bearing", []), list) or not all(isinstance(b, dict) for b in data.get("bearing", [])):
            raise InputError(f"--bearings {path!r}: 'bearing' must be an array of tables ([[bearing]])")
    bearings = [dict(b) for b in data.get("bearing", [])]
    names = [str(b.get("name", f"bearing{i}")) for i, b in enumerate(bearings)]
    for item in rings:
        name, sep, node = str(item).partition("=")
        try:
            node_i = int(node)
        except ValueError:
            node_i = -1
        if not sep or not name or node_i < 0:
            raise InputError(f"--ring must be NAME=NODE (a bearing of --bearings and a shaft node >= 0), got {item!r}")
        if name not in names:
            raise InputError(f"--ring {item!r}: no bearing {name!r} in --bearings "
                             f"({', '.join(names) if names else 'no --bearings file given'})")
        bearings[names.index(name)]["node"] = node_i
    data["bearing"] = bearings
    return data


def cmd_import_ross(args) -> int:
    """Build the ROSS rotor, convert it, validate and write the design file."""
    from frbenv.interop.ross import from_ross
    from frbenv.interop.ross_compat import import_ross
    from frbenv.model.design import load_design
    from frbenv.model.errors import InputError
    out = Path(args.out)
    if out.suffix != ".toml":
        raise InputError(f"--out must be a .toml file, got {args.out!r}")
    if out.exists() and not args.overwrite:
        raise InputError(f"--out {args.out!r} exists (add --overwrite to replace it)")
    if not out.parent.is_dir():
        raise InputError(f"--out {args.out!r}: folder {str(out.parent)!r} does not exist")
    extra = read_bearings_file(args.bearings, args.ring)
    import_ross()                              # a missing ROSS is said before the user's module runs
    func = load_rotor_function(args.target)
    try:
        rotor = func()
    except BaseException as exc:
        if isinstance(exc, (KeyboardInterrupt, SystemExit)):
            raise
        raise InputError(f"MODULE:FUNCTION {args.target!r}: the function raised {_where(exc)}") from None
    if not all(hasattr(rotor, a) for a in ("shaft_elements", "disk_elements", "bearing_elements")):
        raise InputError(f"MODULE:FUNCTION {args.target!r} returned {type(rotor).__name__}, not a ross.Rotor")
    design = from_ross(rotor, bearings=extra["bearing"], oil=extra.get("oil"),
                       name=args.name if args.name is not None else extra.get("name"),
                       max_speed_rpm=args.max_speed_rpm if args.max_speed_rpm is not None else extra.get("max_speed_rpm"),
                       unbalance=extra.get("unbalance", ()), stations=extra.get("stations"))
    design.to_toml(out)
    load_design(out)                           # what was written loads back
    kinds = ", ".join(f"{b.name} ({b.type}, node {b.node})" for b in design.bearings) or "none"
    print(f"wrote {out}: {design.name!r}, {len(design.shaft)} shaft elements, {len(design.disks)} disks, bearings: "
          f"{kinds}; top speed {design.max_speed_rpm:g} rpm")
    print(f"next: frb modal {out} --speed-rpm {design.max_speed_rpm:g}")
    return 0

