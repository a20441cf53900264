"""Argument helpers shared by the ``frb`` subcommands of every layer (design, film model, output)."""
from __future__ import annotations

import argparse
from pathlib import Path

from frbenv.model.design import Design, load_design

__all__ = ["add_design_argument", "add_film_model_arguments", "design_from_args", "out_dir"]


def design_from_args(args) -> Design:
    """The design of ``args.design`` (a TOML path, or None: the embedded baseline)."""
    return load_design(args.design)


def add_design_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("design", nargs="?", default=None,
                   help="design TOML file (default: the embedded baseline turbocharger)")


def add_film_model_arguments(p: argparse.ArgumentParser, cost: str = "") -> None:
    """``--film-model``, ``--fdm-grid``, ``--cavitation`` (maps and run-ups)."""
    p.add_argument("--film-model", choices=("short", "fdm"), default=None,
                   help="film model of every fluid-film bearing: short-bearing closed form or finite-difference "
                        "Reynolds (default: each bearing's film_model in the design file, else short)" + cost)
    p.add_argument("--fdm-grid", type=int, nargs=2, default=(48, 12), metavar=("NTHETA", "NZ"),
                   help="finite-difference grid of fdm films (default 48 12; 24 6 is coarse and faster)")
    p.add_argument("--cavitation", choices=("gumbel", "reynolds", "none"), default="gumbel",
                   help="cavitation condition of the fdm films: gumbel (half-Sommerfeld, as the short model; "
                        "default), reynolds (Swift-Stieber by projected SOR) or none")


def out_dir(path: str) -> Path:
    """``path`` as a folder, created if missing."""
    out = Path(path)
    out.mkdir(parents=True, exist_ok=True)
    return out
