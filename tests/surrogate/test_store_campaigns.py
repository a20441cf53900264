"""Stores and campaigns as a user meets them: a path that cannot be a store is a one-line error
naming it; two designs go into one store under campaigns of their own; a campaign of another
design is refused with both designs named."""
import os

import pytest

import frbenv
from frbenv.cli import main
from frbenv.infra.store import EvaluationStore

EXAMPLE = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "semi_floating.toml")
BASE = frbenv.load_design()
SEMI = frbenv.load_design(EXAMPLE)
CHEAP = ["--budget", "3", "--method", "random", "--reference-grid", "0", "--quiet"]


@pytest.mark.parametrize("path", ["/sys/x.db", "/proc/x.db", "/dev/null", "{tmp}", "/sys/kernel/none/x.db"])
def test_a_path_that_cannot_be_a_store_is_a_one_line_error(path, tmp_path, capsys):
    path = path.replace("{tmp}", str(tmp_path))
    assert main(["optimize", "--store", path, "--out", str(tmp_path / "o"), *CHEAP]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert path in err or os.path.dirname(path) in err


def test_two_designs_go_into_one_store_with_default_options(tmp_path, capsys):
    db = str(tmp_path / "s.db")
    assert main(["optimize", "--store", db, "--out", str(tmp_path / "a"), *CHEAP]) == 0
    assert main(["optimize", EXAMPLE, "--store", db, "--out", str(tmp_path / "b"), *CHEAP]) == 0
    with EvaluationStore(db) as st:
        names = sorted(c.name for c in st.campaigns())
        assert names == sorted([f"optimize-random-s0-{BASE.hash[:12]}", f"optimize-random-s0-{SEMI.hash[:12]}"])
        assert all(st.count(campaign=n) == 3 for n in names)
    # the same design again still needs --resume (its own campaign exists)
    capsys.readouterr()
    assert main(["optimize", "--store", db, "--out", str(tmp_path / "a"), *CHEAP]) == 2
    assert "--resume" in capsys.readouterr().err


def test_a_campaign_of_another_design_is_refused_naming_both(tmp_path, capsys):
    db = str(tmp_path / "s.db")
    assert main(["optimize", "--store", db, "--out", str(tmp_path / "a"), "--campaign", "mine", *CHEAP]) == 0
    capsys.readouterr()
    assert main(["optimize", EXAMPLE, "--store", db, "--out", str(tmp_path / "b"), "--campaign", "mine",
                 "--resume", *CHEAP]) == 2
    err = capsys.readouterr().err
    assert "another design" in err and BASE.hash[:12] in err and SEMI.hash[:12] in err


def test_a_store_written_before_hashed_names_resumes_under_its_old_name(tmp_path, capsys):
    db = str(tmp_path / "s.db")
    assert main(["optimize", "--store", db, "--out", str(tmp_path / "a"), "--campaign", "optimize-random-s0",
                 *CHEAP]) == 0
    cheap = [a if a != "3" else "5" for a in CHEAP]
    assert main(["optimize", "--store", db, "--out", str(tmp_path / "a"), "--resume", *cheap]) == 0
    with EvaluationStore(db) as st:
        assert [c.name for c in st.campaigns()] == ["optimize-random-s0"]
        assert st.count(campaign="optimize-random-s0") == 5
