"""The ``frb`` command."""
from frbenv.cli.main import build_parser, main

__all__ = ["build_parser", "main"]
