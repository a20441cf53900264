"""NonlinearMap as a result: its best cell when no cell is feasible, and a save/load round trip
that keeps every field (settings and wall time included)."""
import json
import math

import numpy as np
import pytest

from frbenv.bifurcation.maps import FIELDS, NonlinearMap


def _map(top):
    top = np.asarray(top, dtype=float)
    metrics = {f: np.full(top.shape, np.nan) for f in FIELDS}
    metrics["top_pp_um"] = top
    return NonlinearMap("inner", "outer", np.array([0.8, 1.2]), np.array([0.9, 1.1, 1.3]), 220_000.0,
                        "compressor_nose", metrics, {220_000.0: top}, wall_s=12.5,
                        settings={"fractions": [0.5, 1.0], "unbalance_scale": 0.0, "note": "µm"})


def test_best_is_none_when_every_point_touched_or_failed():
    m = _map(np.full((2, 3), np.nan))
    assert m.best() is None
    s = m.summary()
    assert s["best_nonlinear"] is None
    from frbenv.infra.jsonout import dumps_strict
    assert json.loads(dumps_strict(s))["best_nonlinear"] is None


def test_best_is_the_smallest_finite_cell():
    m = _map([[np.nan, 80.0, math.inf], [75.0, np.nan, 90.0]])
    assert m.best() == {"inner": 1.2, "outer": 0.9, "top_pp_um": 75.0}


def test_save_load_keeps_settings_and_wall_time(tmp_path):
    m = _map([[70.0, 80.0, 85.0], [75.0, np.nan, 90.0]])
    m.save(tmp_path / "m.npz")
    back = NonlinearMap.load(tmp_path / "m.npz")
    assert back.settings == m.settings and back.wall_s == pytest.approx(12.5)
    assert (back.x_name, back.y_name, back.station, back.speed_rpm) == (m.x_name, m.y_name, m.station, m.speed_rpm)
    np.testing.assert_array_equal(back.top_pp_um, m.top_pp_um)
    assert back.best() == m.best()
