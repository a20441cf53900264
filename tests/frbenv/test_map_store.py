"""Log-dec maps persisted point by point (the linear point key) in the evaluation store: same map, read
back, resumed."""
import json

import numpy as np
import pytest

import frbenv
from frbenv.cli import main
from frbenv.linear import logdec_map
from frbenv.infra.store import EvaluationStore

DESIGN = frbenv.load_design()
INNER, OUTER = np.array([0.9, 1.2, 1.5]), np.array([0.9, 1.3])


def test_stored_map_equals_the_plain_one_and_reads_back(tmp_path):
    plain = logdec_map(DESIGN, INNER, OUTER, 200_000)
    db = tmp_path / "m.db"
    first = logdec_map(DESIGN, INNER, OUTER, 200_000, store=db)
    np.testing.assert_array_equal(first.min_logdec, plain.min_logdec)
    np.testing.assert_array_equal(first.limiting_family, plain.limiting_family)
    for f in plain.family_min_logdec:
        np.testing.assert_array_equal(first.family_min_logdec[f], plain.family_min_logdec[f])
    with EvaluationStore(db) as st:
        assert st.count("linear") == 6
        created = sorted(r.created_at for r in st.records("linear"))
    again = logdec_map(DESIGN, INNER, OUTER, 200_000, store=db)
    np.testing.assert_array_equal(again.min_logdec, plain.min_logdec)
    with EvaluationStore(db) as st:
        assert sorted(r.created_at for r in st.records("linear")) == created


def test_an_interrupted_map_resumes_computing_only_the_missing_rows(tmp_path):
    db = tmp_path / "m.db"
    logdec_map(DESIGN, INNER[:1], OUTER, 200_000, store=db, campaign="part")     # "killed" after one row
    with EvaluationStore(db) as st:
        done = st.records("linear")
    assert len(done) == 2
    full = logdec_map(DESIGN, INNER, OUTER, 200_000, store=db)
    with EvaluationStore(db) as st:
        rows = {r.key: r for r in st.records("linear")}
    assert len(rows) == 6 and all(rows[r.key].created_at == r.created_at for r in done)
    assert full.min_logdec[0] == pytest.approx(np.array([r.metrics["min_logdec"] for r in done]))
    # another speed is another evaluation
    logdec_map(DESIGN, INNER[:1], OUTER, 180_000, store=db)
    with EvaluationStore(db) as st:
        assert st.count("linear") == 8


def test_frb_map_store(tmp_path, capsys):
    db = tmp_path / "runs.db"
    args = ["map", "--grid", "3", "--speed-rpm", "150000", "--quiet", "--out", str(tmp_path / "o"), "--store", str(db)]
    assert main(args) == 0
    summary = json.loads((tmp_path / "o" / "logdec_map.json").read_text())
    assert main(args) == 0
    assert json.loads((tmp_path / "o" / "logdec_map.json").read_text())["best"] == summary["best"]
    with EvaluationStore(db) as st:
        assert st.count("linear") == 9


@pytest.mark.parametrize("args, message", [(["--grid", "1"], "--grid must be >= 2"),
                                           (["--x", "foo"], "invalid choice: 'foo'"),
                                           (["--x", "inner", "--y", "inner"], "the two map axes must differ")])
def test_frb_map_bad_options_are_named(tmp_path, capsys, args, message):
    try:
        code = main(["map", "--quiet", "--out", str(tmp_path), *args])
    except SystemExit as exc:          # argparse rejects choices itself
        code = exc.code
    assert code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "logdec_map.png").exists()
