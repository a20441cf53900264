"""The layering rule: physics modules import no Gymnasium, scikit-learn, torch or stable-baselines3;
envs, surrogate and agents are layers on top (imports point one way: agents → surrogate → frbenv)."""
import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ML = ("gymnasium", "sklearn", "torch", "stable_baselines3")
#: application layers inside frbenv/ that may drive the search loops (imports inside functions only)
APP = {"cli.py", "demo.py"}


def _imports(path: Path, top_level_only: bool):
    tree = ast.parse(path.read_text(), filename=str(path))
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    for node in nodes:
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module


@pytest.mark.parametrize("path", sorted(p for p in (ROOT / "frbenv").glob("*.py")), ids=lambda p: p.name)
def test_physics_modules_import_no_ml_library(path):
    names = set(_imports(path, top_level_only=path.name in APP))
    top = {n.split(".")[0] for n in names}
    bad = sorted(top & set(ML)) + sorted(top & {"surrogate", "agents"} if path.name not in APP else [])
    assert not bad, f"{path.name} imports {bad}"


def test_surrogate_does_not_import_agents():
    for path in (ROOT / "surrogate").glob("*.py"):
        assert not [n for n in _imports(path, False) if n.split(".")[0] == "agents"], path.name


def test_importing_the_physics_loads_no_sklearn_or_torch():
    code = ("import sys, frbenv.linear, frbenv.nonlinear.runup, frbenv.signal.spectra, frbenv.films.ring, frbenv.films.short; "
            "print(','.join(m for m in ('sklearn', 'torch', 'stable_baselines3') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == ""


def test_the_frb_command_starts_without_sklearn_torch_or_the_optimisers():
    code = ("import sys; from frbenv.cli import build_parser; build_parser(); "
            "print(','.join(m for m in ('sklearn', 'torch', 'stable_baselines3', 'surrogate.gp', 'scipy.stats') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == ""


def test_surrogate_exports_load_lazily_and_completely():
    import surrogate
    assert sorted(surrogate.__all__) == sorted(surrogate._WHERE)
    for name in surrogate.__all__:
        assert getattr(surrogate, name).__module__.startswith("surrogate.")
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        surrogate.nope
