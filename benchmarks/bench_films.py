"""Film-kernel and FRB-equilibrium speed: numba kernels vs plain NumPy, side by side in one run.

    python benchmarks/bench_films.py [--n 1000000]

* ns per short-bearing force evaluation from a numba loop (target ≤ 100 ns), with and without the
  analytic Jacobians, against the same closed form vectorised in plain NumPy (kept here) and
  called per state from Python;
* µs per floating-ring-bearing equilibrium (target ≤ 100 µs): the numba kernel, the public
  ``frbenv.films.ring.ring_equilibrium`` (validation, viscosities, K/C, result dataclasses) and a
  plain NumPy/SciPy implementation of the same equations (scipy.optimize.brentq, kept here).
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from numba import njit  # noqa: E402
from scipy.optimize import brentq  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import median_time, record  # noqa: E402

from frbenv.model.design import load_design  # noqa: E402
from frbenv.films.short import short_bearing_force, short_bearing_force_jacobian, film_torques  # noqa: E402
from frbenv.films.ring import ring_equilibrium  # noqa: E402
from frbenv.films.short_ring import _N_OUT, _ring_kernel  # noqa: E402
from frbenv.model.oil import film_viscosities_pa_s  # noqa: E402
from frbenv.rotor import static_deflection  # noqa: E402
from frbenv.model.units import GRAVITY_M_S2, RPM_TO_RAD_S  # noqa: E402

MU, R, L, C = 0.01, 4.5e-3, 4.5e-3, 15e-6


# ---------------------------------------------------------------------------------------------
# plain NumPy references (same equations as frbenv.films.short / frbenv.films.ring, written independently)
def numpy_force(x, y, vx, vy, wj, wb, mu, radius, length, clearance):
    """Vectorised closed form of docs/validation.md §1 (arrays in, arrays out)."""
    X, Y = x / clearance, y / clearance
    rho = X * X + Y * Y
    wbar = wj + wb
    a1 = wbar * Y + 2.0 * vx / clearance
    a2 = 2.0 * vy / clearance - wbar * X
    am = np.hypot(a1, a2)
    safe = np.where(am > 0, am, 1.0)
    tx, ty = a1 / safe, a2 / safe
    q = X * tx + Y * ty
    s2 = 1.0 - rho
    s = np.sqrt(s2)
    w = 1.0 / s2
    D = s2 + q * q
    T = 0.5 * np.pi + np.arctan2(q, s)
    ct = 2 * q * w / D + 2 * T * w / s
    cr = 6 * q * q * w * w / D + 4 * q * q * w / D**2 + 6 * q * T * w * w / s + 4 / D**2
    g = -0.25 * mu * radius * length**3 / clearance**2 * am
    return g * (ct * tx + cr * X), g * (ct * ty + cr * Y)


def _np_z(wbar):
    if wbar <= 0:
        return 0.0
    g = lambda u: u + np.log1p(np.exp(2 * u)) + 0.5 * np.log(16 * np.exp(2 * u) + np.pi**2) - np.log(4 * wbar)
    hi = min(np.log(4 * wbar / np.pi), 0.25 * np.log(wbar))
    return float(np.exp(brentq(g, hi - 40.0, hi, xtol=1e-15)))


def numpy_ring_equilibrium(omega, ri, ci, li, mui, ro, co, lo, muo, load, ring_weight):
    """Ring speed ratio, eccentricities and K, C of both films with NumPy scalars and SciPy brentq."""
    wi = np.hypot(*load)
    carried = (load[0], load[1] + ring_weight)
    wo = np.hypot(*carried)

    def torque(lam):
        zi = _np_z(wi * ci**2 / (mui * omega * (1 + lam) * ri * li**3))
        zo = _np_z(wo * co**2 / (muo * omega * lam * ro * lo**3))
        t = (2 * np.pi * mui * ri**3 * li * omega * (1 - lam) * np.sqrt(1 + zi**2) / ci
             - 2 * np.pi * muo * ro**3 * lo * omega * lam * np.sqrt(1 + zo**2) / co)
        for w, c, z in ((wi, ci, zi), (wo, co, zo)):
            t -= 0.5 * w * c * np.pi * z / (np.sqrt(1 + z * z) * np.sqrt(16 * z * z + np.pi**2))
        return t

    lam = brentq(torque, 1e-9, 1.0, xtol=1e-14)
    out = []
    for f_req, wbar, mu, r, l, c in ((-np.asarray(load), omega * (1 + lam), mui, ri, li, ci),
                                     (-np.asarray(carried), omega * lam, muo, ro, lo, co)):
        w = np.hypot(*f_req)
        z = _np_z(w * c**2 / (mu * wbar * r * l**3))
        e2 = z * z / (1 + z * z)
        s2 = 1 - e2
        e = np.sqrt(e2)
        h0 = 1 / (np.pi**2 * s2 + 16 * e2) ** 1.5
        a = h0 * np.array([[4 * (np.pi**2 * (2 - e2) + 16 * e2),
                            np.pi * (np.pi**2 * s2**2 - 16 * e2**2) / (e * np.sqrt(s2))],
                           [-np.pi * (np.pi**2 * s2 * (1 + 2 * e2) + 32 * e2 * (1 + e2)) / (e * np.sqrt(s2)),
                            4 * (np.pi**2 * (1 + 2 * e2) + 32 * e2 * (1 + e2) / s2)]])
        bxy = -8 * h0 * (np.pi**2 * (1 + 2 * e2) - 16 * e2)
        b = np.array([[h0 * 2 * np.pi * np.sqrt(s2) * (np.pi**2 * (1 + 2 * e2) - 16 * e2) / e, bxy],
                      [bxy, h0 * 2 * np.pi * (np.pi**2 * s2**2 + 48 * e2) / (e * np.sqrt(s2))]])
        th = np.arctan2(f_req[1], f_req[0]) - 0.5 * np.pi
        rot = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        out.append((e, rot @ (w / c * a) @ rot.T, rot @ (w / (c * wbar) * b) @ rot.T))
    return lam, out


# ---------------------------------------------------------------------------------------------
@njit(cache=True)
def _loop_force(s, mu, radius, length, clearance):
    acc = 0.0
    for i in range(s.shape[0]):
        fx, fy = short_bearing_force(s[i, 0], s[i, 1], s[i, 2], s[i, 3], s[i, 4], s[i, 5],
                                     mu, radius, length, clearance)
        acc += fx + fy
    return acc


@njit(cache=True)
def _loop_jacobian(s, mu, radius, length, clearance):
    acc = 0.0
    for i in range(s.shape[0]):
        r = short_bearing_force_jacobian(s[i, 0], s[i, 1], s[i, 2], s[i, 3], s[i, 4], s[i, 5],
                                         mu, radius, length, clearance)
        acc += r[0] + r[2] + r[6] + r[11]
    return acc


@njit(cache=True)
def _loop_torques(s, mu, radius, length, clearance):
    acc = 0.0
    for i in range(s.shape[0]):
        t = film_torques(s[i, 0], s[i, 1], s[i, 2], s[i, 3], s[i, 4], s[i, 5],
                         mu, radius, length, clearance, True, True)
        acc += t[0] + t[2]
    return acc


@njit(cache=True)
def _loop_ring(args, loads, out):
    acc = 0.0
    for i in range(loads.shape[0]):
        _ring_kernel(args[0], args[1], args[2], args[3], args[4], args[5], args[6], args[7],
                     args[8], 0.0, loads[i], 0.0, loads[i] + args[9], 1.0, 0.0, out)
        acc += out[0]
    return acc


def states(n, seed=0):
    rng = np.random.default_rng(seed)
    e = rng.uniform(0.0, 0.9, n)
    th = rng.uniform(0, 2 * np.pi, n)
    s = np.empty((n, 6))
    s[:, 0] = e * C * np.cos(th)
    s[:, 1] = e * C * np.sin(th)
    s[:, 2:4] = rng.normal(0.0, 1.0, (n, 2)) * C * 1e3
    s[:, 4] = rng.uniform(1e3, 2e4, n)
    s[:, 5] = rng.uniform(0.0, 5e3, n)
    return s


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000, help="states per timing loop")
    args = ap.parse_args()
    n = args.n
    s = states(n)

    # correctness of the NumPy reference against the kernel before timing anything
    fxn, fyn = numpy_force(*s.T, MU, R, L, C)
    k = np.array([short_bearing_force(*row, MU, R, L, C) for row in s[:1000]])
    assert np.allclose(k, np.c_[fxn[:1000], fyn[:1000]], rtol=1e-12, atol=0)

    _loop_force(s[:10], MU, R, L, C), _loop_jacobian(s[:10], MU, R, L, C), _loop_torques(s[:10], MU, R, L, C)
    ns = {}
    ns["force"] = median_time(lambda: _loop_force(s, MU, R, L, C), repeat=7, warmup=1) / n * 1e9
    ns["jacobian"] = median_time(lambda: _loop_jacobian(s, MU, R, L, C), repeat=7, warmup=1) / n * 1e9
    ns["torques"] = median_time(lambda: _loop_torques(s, MU, R, L, C), repeat=7, warmup=1) / n * 1e9
    cols = [np.ascontiguousarray(c) for c in s.T]
    ns["numpy_vec"] = median_time(lambda: numpy_force(*cols, MU, R, L, C), repeat=7, warmup=1) / n * 1e9
    m = 20_000
    rows = [tuple(r) for r in s[:m]]
    ns["py_call"] = median_time(lambda: [short_bearing_force(*r, MU, R, L, C) for r in rows], repeat=5) / m * 1e9
    ns["numpy_scalar"] = median_time(lambda: [numpy_force(*r, MU, R, L, C) for r in rows[:2000]], repeat=3) / 2000 * 1e9

    # ring equilibrium: baseline turbine-side FRB at 220 krpm under its static reaction
    d = load_design()
    b = d.floating_ring_bearings[-1]
    load = static_deflection(d).load_on_bearing_n(b.name)
    mui, muo = film_viscosities_pa_s(d.oil)
    omega = 220_000 * RPM_TO_RAD_S
    wr = -b.ring_mass * GRAVITY_M_S2
    geo = (omega, b.journal_radius_m, b.inner_clearance_m, b.inner_length_m, mui, b.ring_outer_radius_m,
           b.outer_clearance_m, b.outer_length_m, muo)
    eq = ring_equilibrium(b, d.oil, 220_000, load)
    lam_np, films_np = numpy_ring_equilibrium(*geo, load, wr)
    assert abs(lam_np - eq.ring_speed_ratio) <= 1e-10
    assert np.allclose(films_np[0][1], eq.inner.stiffness_n_m, rtol=1e-9)
    assert np.allclose(films_np[1][2], eq.outer.damping_ns_m, rtol=1e-9)
    nr = 20_000
    loads = np.linspace(0.5, 2.0, nr) * load[1]     # vary the load so nothing is cached
    kargs = np.array(geo + (wr,))
    out = np.empty(_N_OUT)
    _loop_ring(kargs, loads[:2], out)
    us = {}
    us["kernel"] = median_time(lambda: _loop_ring(kargs, loads, out), repeat=7, warmup=1) / nr * 1e6
    us["api"] = median_time(lambda: [ring_equilibrium(b, d.oil, 220_000, (0.0, w)) for w in loads[:2000]],
                            repeat=5) / 2000 * 1e6
    us["api_mu"] = median_time(lambda: [ring_equilibrium(b, None, 220_000, (0.0, w), viscosities_pa_s=(mui, muo))
                                        for w in loads[:2000]], repeat=5) / 2000 * 1e6
    us["numpy"] = median_time(lambda: [numpy_ring_equilibrium(*geo, (0.0, w), wr) for w in loads[:100]],
                              repeat=3) / 100 * 1e6

    lines = [
        f"States: {n} random (ε < 0.9, random velocities and spins); median of 7 loops.",
        "",
        "| what | numba kernel | plain NumPy | ratio NumPy/numba |",
        "|---|---|---|---|",
        f"| force, per state (numba loop vs NumPy vectorised over {n}) | {ns['force']:.1f} ns | "
        f"{ns['numpy_vec']:.1f} ns | {ns['numpy_vec'] / ns['force']:.1f}x |",
        f"| force, one call from Python (kernel vs NumPy on scalars) | {ns['py_call']:.0f} ns | "
        f"{ns['numpy_scalar']:.0f} ns | {ns['numpy_scalar'] / ns['py_call']:.0f}x |",
        f"| force + 2x2 Jacobians (x,y), (vx,vy) + dF/dω̄, per state | {ns['jacobian']:.1f} ns | – | – |",
        f"| torques + power loss (incl. force), per state | {ns['torques']:.1f} ns | – | – |",
        f"| FRB equilibrium (ring speed, both films, K, C), kernel from a numba loop | {us['kernel']:.2f} µs | "
        f"{us['numpy']:.0f} µs | {us['numpy'] / us['kernel']:.0f}x |",
        f"| FRB equilibrium, public `ring_equilibrium` (oil, checks, dataclasses) | {us['api']:.1f} µs | – | "
        f"{us['numpy'] / us['api']:.0f}x |",
        f"| same with viscosities given (no oil evaluation) | {us['api_mu']:.1f} µs | – | – |",
        "",
        f"Targets: ≤ 100 ns per force evaluation, ≤ 100 µs per FRB equilibrium. Equilibrium case: baseline "
        f"'{b.name}' at 220 krpm, loads 0.5–2 × its static reaction; NumPy/SciPy reference = brentq on the "
        f"same torque balance (checked equal to 1e-10 before timing).",
    ]
    record("bench_films: film kernels and FRB equilibrium", lines)


if __name__ == "__main__":
    t0 = time.perf_counter()
    main()
    print(f"(total {time.perf_counter() - t0:.1f} s)")
