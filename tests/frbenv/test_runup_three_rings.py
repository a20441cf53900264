"""Run-ups of a rotor on three floating ring bearings (issue 28, item 4): the baseline turbocharger
with a copy of its compressor-side bearing added at node 9, between the two. Its weight is
statically indeterminate on the films; the start equilibrium is found by continuation in the
weight (frbenv.nonlinear.equilibrium)."""
import dataclasses

import numpy as np
import pytest

import frbenv
import frbenv.nonlinear.equilibrium as equilibrium
from frbenv.films.short import short_bearing_force
from frbenv.linear.system import film_equilibria, prepare
from frbenv.model.errors import FrbError
from frbenv.model.oil import film_viscosities_pa_s
from frbenv.model.units import GRAVITY_M_S2, RPM_TO_RAD_S
from frbenv.nonlinear.runup import simulate
from frbenv.rotor import assemble

BASE = frbenv.load_design()
MIDDLE = dataclasses.replace(BASE.floating_ring_bearings[0], name="middle", node=9)
THREE = dataclasses.replace(BASE, name="three-ring turbocharger", bearings=BASE.bearings + (MIDDLE,),
                            stations={**BASE.stations, "middle": 9})


def _start(design, rpm, **kw):
    return simulate(design, rpm, rpm, 1e-6, unbalance_scale=0.0, **kw)


def _film_forces(design, r, rpm, g=GRAVITY_M_S2):
    """(inner film force on each journal, net force on each ring), N, at the first sample of r."""
    om = rpm * RPM_TO_RAD_S
    mu_i, mu_o = film_viscosities_pa_s(design.oil)
    inner, ring = [], []
    for k, b in enumerate(design.floating_ring_bearings):
        om_r = r.ring_speed_ratio[0, k] * om
        dx, dy = r.journal_xy_m[0, k] - r.ring_xy_m[0, k]
        fi = np.array(short_bearing_force(dx, dy, 0.0, 0.0, om, om_r, mu_i, b.journal_radius_m,
                                          b.inner_length_m, b.inner_clearance_m)[:2])
        rx, ry = r.ring_xy_m[0, k]
        fo = np.array(short_bearing_force(rx, ry, 0.0, 0.0, om_r, 0.0, mu_o, b.ring_outer_radius_m,
                                          b.outer_length_m, b.outer_clearance_m)[:2])
        inner.append(fi)
        ring.append(fo - fi + np.array([0.0, -b.ring_mass * g]))
    return np.array(inner), np.array(ring)


@pytest.mark.parametrize("rpm", [10_000, 60_000, 150_000])
def test_start_state_balances_the_weight_and_its_moment(rpm):
    """Σ inner film forces on the journals = the rotor weight, their moment = the weight's
    (rigid-body balance, both planes), each ring in balance (outer film, inner film, ring weight):
    all to 1e-6 of the weight (moments: of weight × rotor length). The middle bearing carries a
    real share (the state is not a two-bearing one)."""
    r = _start(THREE, rpm)
    assert r.completed and len(r.bearing_names) == 3
    rotor = assemble(THREE)
    fg = rotor.gravity_force(GRAVITY_M_S2)
    weight = -fg[1::4].sum()
    z = rotor.node_z_m
    length = z.max() - z.min()
    fi, ring = _film_forces(THREE, r, rpm)
    zb = z[[b.node for b in THREE.floating_ring_bearings]]
    assert np.abs(fi[:, 0].sum()) <= 1e-6 * weight
    assert fi[:, 1].sum() == pytest.approx(weight, rel=1e-6)
    # y–z plane: rigid tilt y = z, θx = −1 (docs/architecture.md); x–z plane: gravity has no moment
    m_gravity = (z * fg[1::4]).sum() - fg[2::4].sum()
    assert abs((zb * fi[:, 1]).sum() + m_gravity) <= 1e-6 * weight * length
    assert abs((zb * fi[:, 0]).sum()) <= 1e-6 * weight * length
    assert np.abs(ring).max() <= 1e-6 * weight
    assert fi[2, 1] > 0.05 * weight


@pytest.mark.parametrize("design", [THREE, BASE], ids=["three rings", "two rings"])
@pytest.mark.parametrize("rpm", [10_000, 20_000])
def test_ring_speed_ratios_are_the_linear_screens_at_the_start_loads(design, rpm):
    """At low speed the start state's ring speed ratios, ring positions and journal offsets are the
    linear screen's ring equilibria (frbenv.linear.system.film_equilibria, torque balance) under
    the loads the start state's journals carry: ratios to 1e-6 relative, positions to 1e-6 of the
    clearances. (Two rings: those loads are the linear screen's own pinned-support loads, to 1e-6.
    Three: the linear screen pins the journals, a different statically indeterminate load split
    the start state does not have.)"""
    r = _start(design, rpm)
    fi, _ = _film_forces(design, r, rpm)
    frozen = prepare(design)
    loads = tuple(tuple(float(v) for v in -f) for f in fi)       # load on the bearing = −film force
    if design is BASE:
        np.testing.assert_allclose(loads, frozen.loads_n, rtol=0, atol=1e-6 * np.abs(frozen.loads_n).max())
    eqs = film_equilibria(dataclasses.replace(frozen, loads_n=loads), rpm)
    for k, (b, eq) in enumerate(zip(design.floating_ring_bearings, eqs)):
        assert r.ring_speed_ratio[0, k] == pytest.approx(eq.ring_speed_ratio, rel=1e-6)
        ci, co = b.inner_clearance_m, b.outer_clearance_m
        assert np.abs(r.ring_xy_m[0, k] - eq.ring_position_m).max() <= 1e-6 * co
        offset = r.journal_xy_m[0, k] - r.ring_xy_m[0, k]
        assert np.abs(offset - (eq.journal_position_m - eq.ring_position_m)).max() <= 1e-6 * ci


def test_start_state_does_not_depend_on_the_continuation_path(monkeypatch):
    """A first load fraction of 0.5 (its Newton from the pinned guess fails; the continuation
    falls back to 5e-4) reaches the same start state as the default 1e-3, to 1e-9 of the clearance."""
    a = _start(THREE, 60_000)
    monkeypatch.setattr(equilibrium, "S0", 0.5)
    b = _start(THREE, 60_000)
    assert np.abs(a.journal_xy_m[0] - b.journal_xy_m[0]).max() <= 1e-9 * MIDDLE.inner_clearance_m
    assert np.abs(a.ring_xy_m[0] - b.ring_xy_m[0]).max() <= 1e-9 * MIDDLE.outer_clearance_m
    np.testing.assert_allclose(a.ring_speed_ratio[0], b.ring_speed_ratio[0], rtol=1e-9)


@pytest.mark.parametrize("start_rpm", [30_000, 60_000])
def test_short_runup_whirl_is_bounded(start_rpm):
    """A 2 krpm run-up in 20 ms with the design's unbalance: completed without contact, every
    output finite, peak film eccentricity below 0.9 (contact limit 0.98), the journals' whirl about
    their start positions below a third of inner + outer clearance, ring speed ratios in (0, 1)."""
    r = simulate(THREE, start_rpm, start_rpm + 2_000, 0.02)
    assert r.completed and r.contact is None
    for f in ("station_xy_m", "journal_xy_m", "ring_xy_m", "ring_speed_ratio", "eccentricity"):
        assert np.all(np.isfinite(getattr(r, f))), f
    assert r.peak_eccentricity.max() < 0.9
    whirl = np.linalg.norm(r.journal_xy_m - r.journal_xy_m[0], axis=2).max(axis=0)
    bound = np.array([b.inner_clearance_m + b.outer_clearance_m for b in THREE.floating_ring_bearings]) / 3
    assert np.all(whirl < bound) and np.all(whirl > 1e-3 * bound)        # it whirls, boundedly
    assert np.all((r.ring_speed_ratio > 0) & (r.ring_speed_ratio < 1))


def test_no_equilibrium_is_a_clear_message(tmp_path, capsys):
    """No start state: an FrbError naming the start speed and the lowest workable one (500 rpm:
    a film in contact) or where the load continuation stopped (100 000 m/s² of gravity: no
    equilibrium at any start speed), never a traceback; the CLI exits 2 with the message."""
    with pytest.raises(FrbError, match=r"start speed 500 rpm: .*lowest workable start speed is about"):
        simulate(THREE, 500, 60_000, 1e-3)
    with pytest.raises(FrbError, match=r"at 60000 rpm: the load continuation on its 3 floating ring "
                                       r"bearings stopped at 0\.\d+ of the rotor weight"):
        simulate(THREE, 60_000, 60_000, 1e-3, gravity_m_s2=1e5)
    from frbenv.cli.main import main
    path = tmp_path / "three.toml"
    THREE.to_toml(path)
    rc = main(["runup", str(path), "--start-rpm", "500", "--stop-rpm", "60000", "--duration-s", "0.001",
               "--quiet", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and "lowest workable start speed" in err and "Traceback" not in err
