"""The house: imports point one way (agents -> surrogate -> frbenv; inside frbenv from the
environments down to the data model, docs/architecture.md), with no exception list.

The layer contracts themselves are import-linter's (pyproject.toml); these tests run them and check
what import-linter cannot see: strings naming the upper layers, module sizes, a core install
without the RL extra, and that the old public paths still import."""
import ast
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("frbenv", "surrogate", "agents")
MAX_MODULE_LINES = 650          # "about 600"
MODULE_PATH = re.compile(r"(surrogate|agents)((\.\w+)+(:\w+)?|:\w+)")   # an importlib or entry-point string


def _modules(package: str):
    return sorted((ROOT / package).rglob("*.py"))


@pytest.mark.skipif(shutil.which("lint-imports") is None and not (Path(sys.executable).parent / "lint-imports").exists(),
                    reason="import-linter is a dev dependency; CI installs it and also runs it as a step")
def test_import_linter_contracts_are_kept():
    exe = shutil.which("lint-imports") or str(Path(sys.executable).parent / "lint-imports")
    out = subprocess.run([exe], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    assert "broken" not in out.stdout.lower().replace("0 broken", "")


@pytest.mark.parametrize("path", _modules("frbenv"), ids=lambda p: str(p.relative_to(ROOT)))
def test_frbenv_never_names_the_layers_above_it(path):
    """Not even as an importlib string: their subcommands come in through entry points."""
    tree = ast.parse(path.read_text(), filename=str(path))
    bad = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            bad += [a.name for a in node.names if a.name.split(".")[0] in ("surrogate", "agents")]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            bad += [node.module] if node.module.split(".")[0] in ("surrogate", "agents") else []
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            bad += [node.value] if MODULE_PATH.fullmatch(node.value) else []
    assert not bad, f"{path.name} names {bad}"


@pytest.mark.parametrize("package", PACKAGES)
def test_no_module_is_over_about_600_lines(package):
    big = {str(p.relative_to(ROOT)): n for p in _modules(package)
           if (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES}
    assert not big, big


def test_no_docstring_points_outside_the_repository():
    bad = [str(p.relative_to(ROOT)) for pkg in PACKAGES for p in _modules(pkg)
           if any(s in p.read_text() for s in ("DESIGN.md", "VALIDATION.md", "RUNUP_API.md", "../shared"))]
    assert not bad, bad


def test_importing_the_physics_loads_no_sklearn_torch_or_matplotlib():
    code = ("import sys, frbenv.linear, frbenv.runup, frbenv.spectra, frbenv.films, frbenv.nonlinear.runup; "
            "print(','.join(m for m in ('sklearn', 'torch', 'stable_baselines3', 'matplotlib') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == ""


def test_the_frb_command_starts_without_sklearn_torch_or_the_optimisers():
    code = ("import sys; from frbenv.cli import build_parser; build_parser(); "
            "print(','.join(m for m in ('sklearn', 'torch', 'stable_baselines3', 'surrogate.gp', 'scipy.stats', 'dash', 'plotly') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == ""


def test_subcommands_of_the_upper_layers_come_through_entry_points():
    from importlib.metadata import entry_points

    from frbenv.cli import build_parser
    names = {ep.value.split(":")[0] for ep in entry_points(group="frbenv.commands")}
    assert names == {"surrogate.cli", "surrogate.demo", "agents.cli"}
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    assert {"optimize", "surrogate", "demo", "train", "evaluate", "runup", "map"} <= set(sub.choices)


#: A core install without the [rl] extra, made in this process tree: importing torch,
#: stable-baselines3 or PyYAML fails as if they were not installed.
_WITHOUT_RL = textwrap.dedent("""
    import importlib.abc, sys
    class _NotInstalled(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in ("torch", "stable_baselines3", "yaml"):
                raise ModuleNotFoundError(f"No module named {name!r}", name=name)
    sys.meta_path.insert(0, _NotInstalled())
    from frbenv.cli import main
    code = main(sys.argv[1:])
    assert not [m for m in ("torch", "stable_baselines3") if m in sys.modules]
    sys.exit(code)
""")


@pytest.mark.parametrize("argv", [["modal", "--speed-rpm", "100000"],
                                  ["map", "--grid", "3", "--quiet", "--out", "{tmp}/map"],
                                  ["runup", "--duration-s", "0.05", "--quiet", "--out", "{tmp}/runup"]],
                         ids=["modal", "map", "runup"])
def test_core_install_runs_without_the_rl_extra(argv, tmp_path):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    out = subprocess.run([sys.executable, "-c", _WITHOUT_RL, *argv], capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]


def test_frb_train_without_the_rl_extra_says_what_to_install(tmp_path):
    out = subprocess.run([sys.executable, "-c", _WITHOUT_RL, "train", "--algo", "sac", "--timesteps", "10",
                          "--out", str(tmp_path)], capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 2, out.stderr[-3000:]
    assert "frbenv[rl]" in out.stderr and "Traceback" not in out.stderr


#: A core install without the [ross] extra: importing ROSS fails as if it were not installed.
_WITHOUT_ROSS = textwrap.dedent("""
    import importlib.abc, sys
    class _NotInstalled(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] == "ross":
                raise ModuleNotFoundError(f"No module named {name!r}", name=name)
    sys.meta_path.insert(0, _NotInstalled())
    import frbenv.interop                       # imports without ROSS, and does not import it
    assert "ross" not in sys.modules
    from frbenv.cli import main
    sys.exit(main(sys.argv[1:]))
""")


def test_core_install_runs_without_the_ross_extra(tmp_path):
    out = subprocess.run([sys.executable, "-c", _WITHOUT_ROSS, "modal", "--speed-rpm", "100000"],
                         capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    out = subprocess.run([sys.executable, "-c", _WITHOUT_ROSS, "import-ross", f"{ROOT}/examples/ross_rotor.py:build_rotor",
                          "--bearings", f"{ROOT}/examples/bearings/ross_rings.toml", "--out", str(tmp_path / "x.toml")],
                         capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 2, out.stderr[-3000:]
    assert "frbenv[ross]" in out.stderr and "Traceback" not in out.stderr
    assert not (tmp_path / "x.toml").exists()


@pytest.mark.parametrize("package", PACKAGES)
def test_only_frbenv_interop_imports_ross(package):
    """What the import-linter contract says, checked without import-linter (the Python 3.13 CI venv has none)."""
    bad = []
    for path in _modules(package):
        if path.is_relative_to(ROOT / "frbenv" / "interop"):
            continue
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else (
                [node.module] if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module else [])
            bad += [f"{path.relative_to(ROOT)}: {n}" for n in names if n.split(".")[0] == "ross"]
    assert not bad, bad


def test_old_public_paths_keep_working():
    import frbenv
    from frbenv.films import short_bearing_force
    from frbenv.linear import campbell, logdec_map, stability
    from frbenv.runup import RunUp, simulate
    from frbenv.spectra import analyse
    assert callable(frbenv.load_design) and all(map(callable, (short_bearing_force, campbell, logdec_map,
                                                               stability, simulate, analyse)))
    assert RunUp.__module__.startswith("frbenv.nonlinear")
    import gymnasium as gym
    assert {"frbenv/ClearanceDesign-v0", "frbenv/ClearanceTuning-v0"} <= set(gym.registry)


def test_surrogate_does_not_import_agents():
    for path in _modules("surrogate"):
        tree = ast.parse(path.read_text())
        names = [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
        names += [n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module and n.level == 0]
        assert not [n for n in names if n.split(".")[0] == "agents"], path.name


def test_surrogate_exports_load_lazily_and_completely():
    import surrogate
    assert sorted(surrogate.__all__) == sorted(surrogate._WHERE)
    for name in surrogate.__all__:
        assert getattr(surrogate, name).__module__.startswith("surrogate.")
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        surrogate.nope
