"""Every ``--json`` is strict JSON on stdout alone: each command that has the option, run as a user
runs it (a subprocess), and its stdout parsed by a parser that refuses NaN and Infinity tokens."""
import argparse
import importlib.util
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from frbenv.cli.main import build_parser
from frbenv.infra.jsonout import dumps_strict, finite_or_null

EXAMPLE = os.path.join(os.path.dirname(__file__), "..", "examples", "semi_floating.toml")


def _refuse(token):
    raise ValueError(f"non-strict JSON token {token!r}")


def strict_loads(text: str):
    return json.loads(text, parse_constant=_refuse)


def _json_commands(parser: argparse.ArgumentParser, prefix=()) -> set[tuple[str, ...]]:
    """Every (sub)command path whose parser has a --json option."""
    found = set()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                found |= _json_commands(sub, prefix + (name,))
        elif "--json" in action.option_strings:
            found.add(prefix)
    return found


# the cheapest real run of each command; order matters only for the files one command hands the next
RUNS = {
    ("modal",): ["modal", "--speed-rpm", "100000"],
    ("thermal",): ["thermal", "--speeds", "20000:220000", "--step-rpm", "100000", "--out", "{tmp}/thermal"],
    ("bifurcation",): ["bifurcation", "--speeds", "50000:56000", "--step-rpm", "3000", "--sweep-step-rpm", "6000",
                       "--out", "{tmp}/bif"],
    ("optimize",): ["optimize", "--budget", "6", "--method", "random", "--store", "{tmp}/s.db", "--out",
                    "{tmp}/opt", "--reference-grid", "0", "--quiet"],
    ("surrogate", "fit"): ["surrogate", "fit", "{tmp}/s.db", "--out", "{tmp}/gp.joblib", "--cv", "3"],
    ("surrogate", "check"): ["surrogate", "check", "{tmp}/gp.joblib", "--cv", "3", "--out", "{tmp}/chk"],
    ("train",): ["train", "--timesteps", "20", "--seed", "2", "--out", "{tmp}/run", "--eval-freq", "20",
                 "--eval-episodes", "1", "--quiet"],
    ("evaluate",): ["evaluate", "{tmp}/run/model.zip", "--contexts", "1", "--grid", "3", "--no-polish", "--quiet"],
    ("benchmark",): ["benchmark", "frbenv/Steady2D-v0", "--method", "random", "--seeds", "2", "--budget", "5",
                     "--out", "{tmp}/bench.json", "--quiet"],
}
NONLINEAR_OPTIMIZE = ["optimize", "--fidelity", "steady", "--method", "random", "--budget", "2", "--levels", "2",
                      "--sweep", "0.7,1", "--store", "{tmp}/n.db", "--out", "{tmp}/nopt", "--quiet"]


def test_every_command_with_json_is_run_here():
    assert _json_commands(build_parser()) == set(RUNS)


def test_non_finite_numbers_become_null_and_numpy_values_plain():
    obj = {"a": math.nan, "b": [1.0, math.inf, -math.inf], "c": np.float64("nan"), "d": np.arange(3),
           "e": (np.int64(2), np.array([np.nan, 1.5])), 3: np.bool_(True)}
    assert finite_or_null(obj) == {"a": None, "b": [1.0, None, None], "c": None, "d": [0, 1, 2],
                                   "e": [2, [None, 1.5]], "3": True}
    assert strict_loads(dumps_strict(obj)) == finite_or_null(obj)


@pytest.fixture(scope="module")
def tmp(tmp_path_factory):
    return tmp_path_factory.mktemp("json")


def _frb(argv, tmp):
    argv = [a.replace("{tmp}", str(tmp)) for a in argv] + ["--json"]
    return subprocess.run([sys.executable, "-m", "frbenv.cli", *argv], capture_output=True, text=True,
                          timeout=600, cwd=tmp)


#: frb train and frb evaluate need the [rl] extra (on a core install they refuse, tests/test_hostile_cli.py)
RL = all(importlib.util.find_spec(m) is not None for m in ("torch", "stable_baselines3", "yaml"))


@pytest.mark.parametrize("command", list(RUNS), ids=" ".join)
def test_json_is_strict_and_alone_on_stdout(command, tmp):
    if command in (("train",), ("evaluate",)) and not RL:
        pytest.skip("frb train and frb evaluate need the [rl] extra")
    done = _frb(RUNS[command], tmp)
    assert done.returncode == 0, done.stderr[-2000:]
    data = strict_loads(done.stdout)                 # the whole of stdout is one strict document
    assert isinstance(data, dict) and data
    if command == ("bifurcation",):
        assert "branch from" in done.stderr and "branch from" not in done.stdout   # progress went to stderr


def test_optimize_reports_best_value_at_both_fidelities(tmp):
    lin = strict_loads((tmp / "opt" / "summary.json").read_text()) if (tmp / "opt" / "summary.json").exists() \
        else strict_loads(_frb(RUNS[("optimize",)], tmp).stdout)
    done = _frb(NONLINEAR_OPTIMIZE, tmp)
    assert done.returncode == 0, done.stderr[-2000:]
    non = strict_loads(done.stdout)
    for s in (lin, non):
        assert math.isfinite(s["best"]["value"])
    # nonlinear: the optimiser maximises minus the settled whirl (µm)
    assert non["best"]["value"] == pytest.approx(-non["best"]["amplitude_um"])
