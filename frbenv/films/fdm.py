"""Finite-length Reynolds film by finite differences: the second film model (``film_model="fdm"``).

Same conventions and call shape as :func:`frbenv.films.short.short_bearing_force` (DESIGN.md §2,
VALIDATION.md §1): the journal centre at (x, y) relative to the bearing centre, moving at
(ẋ, ẏ); journal surface spinning at Ω_j, bearing surface at Ω_b; h(θ) = c − x cosθ − y sinθ; the
force returned is the force of the film ON THE JOURNAL, F = −R ∫∫ p (cosθ, sinθ) dz dθ. Pressures
are gauge (ambient = 0).

Model (numerics in :mod:`frbenv.films.fdm_kernels`)::

    1/R² ∂θ(h³ ∂θ p) + ∂z(h³ ∂z p) = 6 μ (Ω_j + Ω_b) ∂θ h + 12 μ ∂t h

with ambient pressure at both lands, optional oil feed at the mid-plane (feed holes held at the
supply pressure, or a circumferential groove whose edges are at the supply pressure), and one of
three cavitation conditions:

* ``"gumbel"`` (default): half-Sommerfeld, the linear solution clipped afterwards,
  p = max(p, p_cav): the condition of the short-bearing π-film kernel, to which it tends for
  L/D → 0; one direct solve without feed holes, and a force that is C¹ in the state (sub-cell
  integration of the clipped field), so K, C by perturbation are smooth over a design map;
* ``"reynolds"``: Reynolds / Swift–Stieber, p ≥ p_cav enforced during the iteration by
  projected SOR (Cryer 1971); the film ruptures with ∂p/∂n = 0. Its discrete free boundary moves
  node by node, which puts grid-scale ripples (a few hundredths of log dec on the baseline at the
  default grid) into K, C by perturbation;
* ``"none"``: full Sommerfeld (negative pressures kept), for verification.

Mass-conserving cavitation (JFO / Elrod–Adams) is not implemented: the Reynolds condition
conserves mass at film rupture but not at reformation, so flows reported under it are those of
the pressurised film (see :class:`FilmSolution`). A natural extension is the Elrod–Adams
universal-variable scheme (Φ with p = Φ·g(Φ), upwinded Couette flux (ω̄R/2)·h(1 + (1−g)Φ) and a
Gauss–Seidel sweep with switch function g, Vijayaraghavan & Keith 1989); it needs the same grid and
column coefficients as here.

Oil supply: the supply pressure of a feed defaults to the oil's ``inlet_pressure_pa``. For the
inner film of a floating ring the oil reaches the ring bore through radial holes in the spinning
ring, whose centrifugal head lowers the supply (the paper's oil-starvation caution):

    p_supply,inner = max(0, p_supply − ½ ρ Ω_r² (R_o² − R_i²))

(:func:`inner_supply_pressure_pa`; R_o, R_i the ring's outer and bore radii, Ω_r its spin).

Speed: the direct separable solve makes the Gümbel and full-film models exact in one pass for
films without holes; PSOR starts from it (cold) or from the previous field (``p0``, warm start in a
run-up). Numbers: benchmarks/bench_reynolds.py and benchmarks/RESULTS.md.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np

from frbenv.films import fdm_kernels as rk
from frbenv.model.feed import (OIL_DENSITY_KG_M3, BearingFeed, Feed, _num, bearing_feed_from_table,  # noqa: F401
                               check_bearing_feed, check_feed_geometry, feed_from_table, inner_supply_pressure_pa,
                               supply_pressure_pa)

if TYPE_CHECKING:  # pragma: no cover
    from frbenv.films.ring import FilmState

__all__ = [
    "Feed",
    "FdmGrid",
    "FilmSolution",
    "DEFAULT_GRID",
    "CAVITATION_MODELS",
    "feed_from_table",
    "supply_pressure_pa",
    "inner_supply_pressure_pa",
    "solve_film",
    "reynolds_force",
    "fdm_force_jacobian",
    "film_coefficients_fdm",
    "film_equilibrium_fdm",
    "make_grid",
    "new_buffers",
    "FILM_MODELS",
    "BearingFeed",
    "bearing_feed_from_table",
    "ring_equilibrium_fdm",
]

#: Film models behind the same interface: the short-bearing closed form and this solver.
FILM_MODELS = ("short", "fdm")

CAVITATION_MODELS = {"none": rk.CAV_NONE, "gumbel": rk.CAV_GUMBEL, "reynolds": rk.CAV_REYNOLDS}

@dataclass(frozen=True)
class FdmGrid:
    """Finite-difference grid of a film.

    ``n_theta`` circumferential cells (periodic); ``n_z`` axial intervals over the whole length
    (even; over the lands only with a groove). ``symmetric`` solves half the film with the mirror
    condition at the mid-plane (the film, its feed and the loading are symmetric in z); False
    solves the full length (verification; a groove then is a line source, width 0).
    """

    n_theta: int = 48
    n_z: int = 12
    symmetric: bool = True

    def __post_init__(self):
        for key in ("n_theta", "n_z"):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
                raise ValueError(f"FdmGrid: {key} must be an integer, got {v!r}")
        if self.n_theta < 8:
            raise ValueError(f"FdmGrid: n_theta must be >= 8, got {self.n_theta}")
        if self.n_z < 4 or self.n_z % 2:
            raise ValueError(f"FdmGrid: n_z must be even and >= 4, got {self.n_z}")


#: Default grid: 48 × 12 (solved on 48 × 7 nodes with the mid-plane mirror).
DEFAULT_GRID = FdmGrid()


def _axial_operator(mode: int, n: int) -> np.ndarray:
    """T_z on unit spacing over the unknown axial levels (see reynolds_kernels.direct_solve)."""
    m = n if mode == rk.MODE_MIRROR else n - 1
    t = np.zeros((m, m))
    for j in range(m):
        t[j, j] = -2.0
        if j > 0:
            t[j, j - 1] = 1.0
        if j < m - 1:
            t[j, j + 1] = 1.0
    if mode == rk.MODE_MIRROR and m > 1:
        t[0, 1] = 2.0
    return t


@functools.lru_cache(maxsize=64)
def _packed(n_theta, n_z, symmetric, feed, cav, p_cav, tol, max_iter, omega) -> np.ndarray:
    if feed is not None and feed.type == "groove":
        mode = rk.MODE_LAND if symmetric else rk.MODE_FULL
        if not symmetric and feed.groove_width_m > 0.0:
            raise ValueError("FdmGrid(symmetric=False) models a groove as a line source: "
                             f"groove_width_m must be 0, got {feed.groove_width_m}")
    else:
        mode = rk.MODE_MIRROR if symmetric else rk.MODE_FULL
    n = n_z // 2 if symmetric else n_z
    t = _axial_operator(mode, n)
    m = t.shape[0]
    ev, v = np.linalg.eig(t)
    ev = ev.real
    v = v.real
    g = np.linalg.solve(v, np.ones(m))
    th = 2.0 * np.pi * np.arange(n_theta) / n_theta
    thp = th + np.pi / n_theta
    trig = np.concatenate([np.cos(th), np.sin(th), np.cos(thp), np.sin(thp)])
    head = np.zeros(rk.G_HEADER)
    head[rk.G_NTH] = n_theta
    head[rk.G_NZ] = n
    head[rk.G_MODE] = mode
    head[rk.G_CAV] = cav
    head[rk.G_PCAV] = p_cav
    if feed is None:
        head[rk.G_FEED] = rk.FEED_NONE
    elif feed.type == "holes":
        head[rk.G_FEED] = rk.FEED_HOLES
        head[rk.G_NHOLES] = feed.n_holes
        head[rk.G_HOLE_R] = 0.5 * feed.hole_diameter_m
        head[rk.G_HOLE_ANGLE] = math.radians(feed.angle_deg)
    else:
        head[rk.G_FEED] = rk.FEED_GROOVE
        head[rk.G_GROOVE_W] = feed.groove_width_m if symmetric else 0.0
    head[rk.G_TOL] = tol
    head[rk.G_MAXIT] = max_iter
    head[rk.G_OMEGA] = omega
    head[rk.G_M] = m
    o = rk.G_HEADER
    head[rk.G_OFF_TRIG] = o
    head[rk.G_OFF_V] = o + trig.size
    head[rk.G_OFF_G] = o + trig.size + m * m
    head[rk.G_OFF_MU] = o + trig.size + m * m + m
    out = np.concatenate([head, trig, v.ravel(), g, -ev])
    out.setflags(write=False)
    return out


def make_grid(grid: FdmGrid = DEFAULT_GRID, feed: Feed | None = None, *,
              cavitation: str = "gumbel", cavitation_pressure_pa: float = 0.0,
              tol: float = 1e-6, max_iter: int = 5000, omega_sor: float | None = None
              ) -> np.ndarray:
    """Packed float64 grid for :func:`frbenv.films.fdm_kernels.fdm_film` (cached, read-only).

    ``tol``: (P)SOR stops when the largest update ≤ tol × the largest |p|. ``omega_sor``: SOR
    factor in (0, 2); None: the optimum of the constant-coefficient problem.
    """
    if not isinstance(grid, FdmGrid):
        raise TypeError(f"grid must be an FdmGrid, got {type(grid).__name__}")
    if feed is not None and not isinstance(feed, Feed):
        raise TypeError(f"feed must be a Feed or None, got {type(feed).__name__}")
    if cavitation not in CAVITATION_MODELS:
        raise ValueError(f"cavitation must be one of {sorted(CAVITATION_MODELS)}, got {cavitation!r}")
    p_cav = _num("make_grid", "cavitation_pressure_pa", cavitation_pressure_pa)
    tol = _num("make_grid", "tol", tol, positive=True)
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
        raise ValueError(f"make_grid: max_iter must be an integer >= 1, got {max_iter!r}")
    if omega_sor is None:
        omega = 0.0
    else:
        omega = _num("make_grid", "omega_sor", omega_sor)
        if not 0.0 < omega < 2.0:
            raise ValueError(f"make_grid: omega_sor must lie in (0, 2), got {omega}")
    return _packed(int(grid.n_theta), int(grid.n_z), bool(grid.symmetric), feed,
                   CAVITATION_MODELS[cavitation], p_cav, tol, int(max_iter), omega)


def new_buffers(packed: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(p, work, mask) arrays for :func:`frbenv.films.fdm_kernels.fdm_film` on ``packed``."""
    nth = int(packed[rk.G_NTH])
    nzn = int(packed[rk.G_NZ]) + 1
    return np.zeros((nth, nzn)), np.zeros((rk.N_COLS + 4, nth)), np.zeros((nth, nzn))


# ---------------------------------------------------------------------------------------------
# result
@dataclass(frozen=True)
class FilmSolution:
    """One finite-difference film solution (force on the journal, torques, flows, pressures).

    ``pressure_pa`` (n_θ, n_levels) holds the solved part of the film at ``theta_rad`` ×
    ``z_m``: with the mid-plane mirror z ∈ [0, L/2] (groove: the land [w/2, L/2]); the full
    length otherwise. ``side_leakage_m3_s``: flow out of both lands; ``feed_flow_m3_s``: flow
    the feed puts into the film (0 without a feed). Under Reynolds/Gümbel cavitation these are
    the flows of the pressurised film (no mass balance through the cavitated zone).
    """

    force_n: np.ndarray
    torque_journal_nm: float
    torque_bearing_nm: float
    power_loss_w: float
    side_leakage_m3_s: float
    feed_flow_m3_s: float
    pressure_pa: np.ndarray
    theta_rad: np.ndarray
    z_m: np.ndarray
    iterations: int
    converged: bool
    supply_pressure_pa: float
    cavitation: str

    @property
    def max_pressure_pa(self) -> float:
        return float(self.pressure_pa.max())


def _frozen(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def _film_args(x, y, vx, vy, omega_journal, omega_bearing, mu, radius, length, clearance):
    where = "reynolds film"
    vals = [_num(where, k, v) for k, v in (("x", x), ("y", y), ("vx", vx), ("vy", vy),
                                           ("omega_journal", omega_journal),
                                           ("omega_bearing", omega_bearing))]
    vals += [_num(where, k, v, positive=True) for k, v in (("mu", mu), ("radius", radius),
                                                           ("length", length),
                                                           ("clearance", clearance))]
    return vals


def _nodes(packed, length):
    nth = int(packed[rk.G_NTH])
    n = int(packed[rk.G_NZ])
    mode = int(packed[rk.G_MODE])
    theta = 2.0 * np.pi * np.arange(nth) / nth
    if mode == rk.MODE_FULL:
        z = np.linspace(-0.5 * length, 0.5 * length, n + 1)
    elif mode == rk.MODE_LAND:
        z = np.linspace(0.5 * packed[rk.G_GROOVE_W], 0.5 * length, n + 1)
    else:
        z = np.linspace(0.0, 0.5 * length, n + 1)
    return theta, z


def solve_film(x: float, y: float, vx: float, vy: float, omega_journal: float,
               omega_bearing: float, mu: float, radius: float, length: float, clearance: float, *,
               grid: FdmGrid = DEFAULT_GRID, feed: Feed | None = None,
               supply_pressure_pa: float | None = None, feed_angle_rad: float = 0.0,
               cavitation: str = "gumbel", cavitation_pressure_pa: float = 0.0,
               tol: float = 1e-6, max_iter: int = 5000, omega_sor: float | None = None,
               p0: np.ndarray | None = None, raise_on_fail: bool = True) -> FilmSolution:
    """Finite-difference Reynolds film at one state.

    Parameters
    ----------
    x, y, vx, vy, omega_journal, omega_bearing, mu, radius, length, clearance : float
        As in :func:`frbenv.films.short.short_bearing_force` (m, m/s, rad/s, Pa s, m).
    grid : FdmGrid
        Finite-difference grid (default 48 × 12, mid-plane mirror).
    feed : Feed, optional
        Oil feed at the mid-plane (holes or groove); None: ambient lands only (plain film).
    supply_pressure_pa : float, optional
        Gauge supply pressure, Pa; default ``feed.pressure_pa`` (0 when that is None: give the
        oil's inlet pressure through :func:`supply_pressure_pa`). Use
        :func:`inner_supply_pressure_pa` for the centrifugal head of a ring's feed holes.
    feed_angle_rad : float
        Extra rotation of the hole pattern (e.g. the ring's rotation angle for ring holes).
    cavitation : {"gumbel", "reynolds", "none"}
        Half-Sommerfeld clipping (default), Swift–Stieber by PSOR, or full film.
    cavitation_pressure_pa : float
        Gauge cavitation pressure p_cav (default 0 = ambient).
    tol, max_iter, omega_sor
        (P)SOR stop (largest update ≤ tol × max |p|), iteration limit, relaxation factor (None:
        the constant-coefficient optimum).
    p0 : array (n_θ, n_levels), optional
        Initial iterate (warm start), e.g. ``previous.pressure_pa``; None: the direct solve.
    raise_on_fail : bool
        Raise :class:`frbenv.model.errors.ConvergenceError` if (P)SOR reaches ``max_iter``.

    Returns
    -------
    FilmSolution
        Force on the journal, torques on journal and bearing surfaces (N m, + from +x toward +y),
        power loss, side leakage and feed flows, pressure field, iterations.
    """
    args = _film_args(x, y, vx, vy, omega_journal, omega_bearing, mu, radius, length, clearance)
    if not math.hypot(args[0], args[1]) < args[9]:
        raise ValueError(f"solve_film: eccentricity ratio must be < 1 (the film closes), got "
                         f"{math.hypot(args[0], args[1]) / args[9]!r}")
    check_feed_geometry(feed, args[8], args[7])
    packed = make_grid(grid, feed, cavitation=cavitation,
                       cavitation_pressure_pa=cavitation_pressure_pa, tol=tol, max_iter=max_iter,
                       omega_sor=omega_sor)
    ps = float(feed.pressure_pa or 0.0) if feed is not None else 0.0
    if supply_pressure_pa is not None:
        ps = _num("solve_film", "supply_pressure_pa", supply_pressure_pa, nonneg=True)
    fa = _num("solve_film", "feed_angle_rad", feed_angle_rad)
    p, work, mask = new_buffers(packed)
    warm = p0 is not None
    if warm:
        a = np.asarray(p0, dtype=float)
        if a.shape != p.shape:
            raise ValueError(f"p0 must have the grid's shape {p.shape}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError("p0 must be finite")
        p[...] = a
    fx, fy, tj, tb, qs, qf, it, status = rk.fdm_film(*args, ps, fa, warm, packed, p, work, mask)
    if status == rk.BAD_INPUT:      # pragma: no cover - inputs are checked above
        raise ValueError("reynolds film: non-finite input")
    if status == rk.NOT_CONVERGED and raise_on_fail:
        from frbenv.model.errors import ConvergenceError
        raise ConvergenceError(f"reynolds film: (P)SOR did not converge in {max_iter} iterations "
                               f"(tol {tol}); raise max_iter or check the state "
                               f"(ε = {math.hypot(x, y) / clearance:.4f})", last=p.copy())
    theta, z = _nodes(packed, args[8])
    power = -(tj * args[4] + tb * args[5] + fx * args[2] + fy * args[3])
    p.setflags(write=False)
    return FilmSolution(force_n=_frozen((fx, fy)), torque_journal_nm=float(tj),
                        torque_bearing_nm=float(tb), power_loss_w=float(power),
                        side_leakage_m3_s=float(qs), feed_flow_m3_s=float(qf), pressure_pa=p,
                        theta_rad=_frozen(theta), z_m=_frozen(z), iterations=int(it),
                        converged=status == rk.OK, supply_pressure_pa=ps, cavitation=cavitation)


def reynolds_force(x, y, vx, vy, omega_journal, omega_bearing, mu, radius, length, clearance,
                   **options) -> tuple[float, float]:
    """(fx, fy) of :func:`solve_film`, N: the drop-in for ``short_bearing_force``."""
    s = solve_film(x, y, vx, vy, omega_journal, omega_bearing, mu, radius, length, clearance,
                   **options)
    return float(s.force_n[0]), float(s.force_n[1])


# ---------------------------------------------------------------------------------------------
# linearisation and static equilibrium
class _Film:
    """One film's fixed data and a warm-started force evaluator (internal)."""

    def __init__(self, omega_journal, omega_bearing, mu, radius, length, clearance, grid, feed,
                 supply_pressure_pa, feed_angle_rad, cavitation, cavitation_pressure_pa, tol,
                 max_iter, omega_sor):
        self.wj, self.wb = float(omega_journal), float(omega_bearing)
        self.mu, self.r, self.l, self.c = mu, radius, length, clearance
        check_feed_geometry(feed, length, radius)
        self.packed = make_grid(grid, feed, cavitation=cavitation,
                                cavitation_pressure_pa=cavitation_pressure_pa, tol=tol,
                                max_iter=max_iter, omega_sor=omega_sor)
        ps = float(feed.pressure_pa or 0.0) if feed is not None else 0.0
        if supply_pressure_pa is not None:
            ps = _num("reynolds", "supply_pressure_pa", supply_pressure_pa, nonneg=True)
        self.ps = ps
        self.fa = _num("reynolds", "feed_angle_rad", feed_angle_rad)
        self.p, self.work, self.mask = new_buffers(self.packed)
        self.base = self.p.copy()
        self.have_base = False
        self.evaluations = 0
        self.iterations = 0

    def full(self, x, y, vx=0.0, vy=0.0, warm=True):
        if warm and self.have_base:
            self.p[...] = self.base
        out = rk.fdm_film(x, y, vx, vy, self.wj, self.wb, self.mu, self.r, self.l, self.c,
                          self.ps, self.fa, warm and self.have_base, self.packed, self.p,
                          self.work, self.mask)
        self.evaluations += 1
        self.iterations += out[6]
        if out[7] != rk.OK:
            from frbenv.model.errors import ConvergenceError
            raise ConvergenceError(f"reynolds film: (P)SOR did not converge at x={x!r}, y={y!r}, "
                                   f"vx={vx!r}, vy={vy!r}", last=self.p.copy())
        return out

    def force(self, x, y, vx=0.0, vy=0.0):
        out = self.full(x, y, vx, vy)
        return np.array([out[0], out[1]])

    def set_base(self, x, y, vx=0.0, vy=0.0):
        out = self.full(x, y, vx, vy, warm=self.have_base)
        self.base[...] = self.p
        self.have_base = True
        return out

    def jacobian(self, x, y, vx, vy, rel_step):
        """∂F/∂(x, y) and ∂F/∂(ẋ, ẏ) by central differences about (x, y, ẋ, ẏ)."""
        h = rel_step * self.c
        hv = rel_step * self.c * max(abs(self.wj + self.wb), 1.0)
        dq = np.empty((2, 2))
        dv = np.empty((2, 2))
        for j, (a, b) in enumerate(((1.0, 0.0), (0.0, 1.0))):
            fp = self.force(x + a * h, y + b * h, vx, vy)
            fm = self.force(x - a * h, y - b * h, vx, vy)
            dq[:, j] = (fp - fm) / (2.0 * h)
            fp = self.force(x, y, vx + a * hv, vy + b * hv)
            fm = self.force(x, y, vx - a * hv, vy - b * hv)
            dv[:, j] = (fp - fm) / (2.0 * hv)
        return dq, dv


_LIN_TOL = 1e-10


def _film(omega_journal, omega_bearing, mu, radius, length, clearance, options) -> _Film:
    opts = dict(grid=DEFAULT_GRID, feed=None, supply_pressure_pa=None, feed_angle_rad=0.0,
                cavitation="gumbel", cavitation_pressure_pa=0.0, tol=_LIN_TOL, max_iter=20000,
                omega_sor=None)
    unknown = set(options) - set(opts)
    if unknown:
        raise TypeError(f"unknown film option(s) {sorted(unknown)}; allowed: {sorted(opts)}")
    opts.update(options)
    where = "reynolds film"
    wj = _num(where, "omega_journal", omega_journal)
    wb = _num(where, "omega_bearing", omega_bearing)
    mu, radius, length, clearance = (_num(where, k, v, positive=True) for k, v in
                                     (("mu", mu), ("radius", radius), ("length", length),
                                      ("clearance", clearance)))
    return _Film(wj, wb, mu, radius, length, clearance, opts["grid"], opts["feed"],
                 opts["supply_pressure_pa"], opts["feed_angle_rad"], opts["cavitation"],
                 opts["cavitation_pressure_pa"], opts["tol"], opts["max_iter"], opts["omega_sor"])


def fdm_force_jacobian(x: float, y: float, vx: float, vy: float, omega_journal: float,
                       omega_bearing: float, mu: float, radius: float, length: float,
                       clearance: float, *, rel_step: float = 1e-4, **options):
    """Force on the journal and its Jacobians by central differences of the FDM film.

    Returns ``(force, dF_dq, dF_dv)``: (2,), (2, 2) N/m and (2, 2) N s/m, ∂F_i/∂q_j with
    q = (x, y), v = (ẋ, ẏ). Steps ``rel_step``·c and ``rel_step``·c·max(|ω̄|, 1 rad/s); every
    perturbed solve is warm-started from the base field and solved to ``tol`` = 1e-10 (override
    through ``options``, which are those of :func:`solve_film` except ``p0``).
    """
    x, y, vx, vy = (_num("fdm_force_jacobian", k, v) for k, v in
                    (("x", x), ("y", y), ("vx", vx), ("vy", vy)))
    rel_step = _num("fdm_force_jacobian", "rel_step", rel_step, positive=True)
    f = _film(omega_journal, omega_bearing, mu, radius, length, clearance, options)
    out = f.set_base(x, y, vx, vy)
    dq, dv = f.jacobian(x, y, vx, vy, rel_step)
    return np.array([out[0], out[1]]), dq, dv


def film_coefficients_fdm(x_m: float, y_m: float, omega_journal: float, omega_bearing: float,
                          mu: float, radius: float, length: float, clearance: float, *,
                          rel_step: float = 1e-4, **options) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and damping of the FDM film about a static journal position.

    The counterpart of :func:`frbenv.films.ring.film_coefficients`: ΔF = −K Δq − C Δq̇ at (x, y) with
    the journal at rest, K = −∂F/∂q, C = −∂F/∂q̇ by central differences (see
    :func:`fdm_force_jacobian`).

    Returns
    -------
    stiffness_n_m, damping_ns_m : numpy.ndarray
        (2, 2) each, [[·xx, ·xy], [·yx, ·yy]].
    """
    x, y = _num("film_coefficients_fdm", "x_m", x_m), _num("film_coefficients_fdm", "y_m", y_m)
    eps = math.hypot(x, y) / _num("film_coefficients_fdm", "clearance", clearance, positive=True)
    if not eps < 1.0:
        raise ValueError(f"eccentricity must be < 1 for film coefficients, got {eps!r}")
    _, dq, dv = fdm_force_jacobian(x, y, 0.0, 0.0, omega_journal, omega_bearing, mu, radius,
                                   length, clearance, rel_step=rel_step, **options)
    return -dq, -dv


def film_equilibrium_fdm(load_n, omega_journal: float, omega_bearing: float, mu: float,
                         radius: float, length: float, clearance: float, *,
                         pressure_torque: bool = True, rel_step: float = 1e-4,
                         force_tol: float = 1e-7, max_newton: int = 50, start_m=None,
                         **options) -> "FilmState":
    """Static equilibrium of one FDM film under ``load_n`` and its K, C.

    The counterpart of :func:`frbenv.films.ring.film_equilibrium` (same :class:`frbenv.films.ring.FilmState`):
    Newton on the journal position with the finite-difference Jacobian (backtracking keeps
    ε < 0.995), from the short-bearing equilibrium (or ``start_m``), until
    |F + load| ≤ ``force_tol`` × |load| (+ 1e-12 N).

    Parameters
    ----------
    load_n : (float, float)
        Static load on the journal, N; the film force balances it.
    omega_journal, omega_bearing, mu, radius, length, clearance : float
        As in :func:`frbenv.films.short.short_bearing_force`; ω̄ = Ω_j + Ω_b must be > 0.
    pressure_torque : bool
        Include −½(r × F)_z in the torques.
    rel_step : float
        Relative step of the central differences (K, C and the Newton Jacobian).
    start_m : (float, float), optional
        Initial journal position, m.
    **options
        Film options of :func:`solve_film` (grid, feed, supply_pressure_pa, cavitation, ...).

    Raises
    ------
    ConvergenceError
        Newton did not reach the tolerance in ``max_newton`` steps.
    """
    from frbenv.films.ring import film_equilibrium

    a = np.asarray(load_n, dtype=float)
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise ValueError(f"load_n must be a finite pair (x, y) in N, got {load_n!r}")
    wj = _num("film_equilibrium_fdm", "omega_journal", omega_journal)
    wb = _num("film_equilibrium_fdm", "omega_bearing", omega_bearing)
    if not wj + wb > 0.0:
        raise ValueError("omega_journal + omega_bearing must be > 0 for a static film equilibrium, "
                         f"got {wj!r} + {wb!r}")
    f = _film(wj, wb, mu, radius, length, clearance, options)
    c = f.c
    if start_m is None:
        s = film_equilibrium(a, wj, wb, f.mu, f.r, f.l, c, pressure_torque=False)
        q = np.array([s.x_m, s.y_m])
        e = math.hypot(*q) / c
        if e > 0.9:
            q *= 0.9 / e
    else:
        q = np.array(_vec(start_m, "start_m"))
    q, out = _static(f, a, q, rel_step, force_tol, max_newton, "film_equilibrium_fdm")
    return _film_state_fdm(f, q, out, a, pressure_torque, rel_step)


def _position_jacobian(f: _Film, q, rel_step):
    h = rel_step * f.c
    jq = np.empty((2, 2))
    for j, (a, b) in enumerate(((1.0, 0.0), (0.0, 1.0))):
        fp = f.force(q[0] + a * h, q[1] + b * h)
        fm = f.force(q[0] - a * h, q[1] - b * h)
        jq[:, j] = (fp - fm) / (2.0 * h)
    return jq


def _vec(v, name):
    a = np.asarray(v, dtype=float)
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be a finite pair (x, y), got {v!r}")
    return float(a[0]), float(a[1])


def _static(f: _Film, a: np.ndarray, q: np.ndarray, rel_step: float, force_tol: float,
            max_newton: int, where: str):
    """Newton on the journal position of film ``f`` until F(q) = −a; returns (q, kernel output)."""
    from frbenv.model.errors import ConvergenceError
    c = f.c
    tol_f = force_tol * float(np.hypot(*a)) + 1e-12
    out = f.set_base(*q)
    r = np.array([out[0], out[1]]) + a
    for _ in range(max_newton):
        rn = float(np.hypot(*r))
        if rn <= tol_f:
            return q, out
        jq = _position_jacobian(f, q, rel_step)
        try:
            step = -np.linalg.solve(jq, r)
        except np.linalg.LinAlgError:
            raise ConvergenceError(f"{where}: singular film Jacobian", last=q.copy()) from None
        lam = 1.0
        while True:
            qn = q + lam * step
            if math.hypot(*qn) / c < 0.995:
                outn = f.full(*qn)
                if np.hypot(outn[0] + a[0], outn[1] + a[1]) < rn or lam < 1e-3:
                    break
            lam *= 0.5
            if lam < 1e-6:
                raise ConvergenceError(f"{where}: line search failed (load beyond the film's "
                                       f"capacity? ε = {math.hypot(*q) / c:.4f})", last=q.copy())
        q = qn
        out = f.set_base(*q)
        r = np.array([out[0], out[1]]) + a
    if np.hypot(*r) > tol_f:
        raise ConvergenceError(f"{where}: |F + W| = {np.hypot(*r):.3e} N after {max_newton} "
                               "Newton steps", last=q.copy())
    return q, out


def _film_state_fdm(f: _Film, q, out, a, pressure_torque: bool, rel_step: float) -> "FilmState":
    from frbenv.films.ring import FilmState
    dq, dv = f.jacobian(q[0], q[1], 0.0, 0.0, rel_step)
    fx, fy, tj, tb = out[0], out[1], out[2], out[3]
    if not pressure_torque:
        half = 0.5 * (q[0] * fy - q[1] * fx)
        tj += half
        tb += half
    eps = math.hypot(*q) / f.c
    w = float(np.hypot(*a))
    if w > 0.0 and eps > 0.0:
        beta = math.atan2(q[1], q[0])
        gam = math.atan2(-a[1], -a[0])
        phi = abs((beta - (gam - math.pi) + math.pi) % (2.0 * math.pi) - math.pi)
    else:
        phi = 0.5 * math.pi
    return FilmState(eccentricity=eps, attitude_angle_rad=float(phi), x_m=float(q[0]),
                     y_m=float(q[1]), force_n=_frozen((fx, fy)), stiffness_n_m=_frozen(-dq),
                     damping_ns_m=_frozen(-dv), omega_journal_rad_s=f.wj, omega_bearing_rad_s=f.wb,
                     viscosity_pa_s=float(f.mu), torque_journal_nm=float(tj),
                     torque_bearing_nm=float(tb), power_loss_w=float(-(tj * f.wj + tb * f.wb)))


def ring_equilibrium_fdm(bearing, oil, speed_rpm: float, load_n, *,
                         ring_speed_ratio: float | None = None, pressure_torque: bool = True,
                         viscosities_pa_s: tuple[float, float] | None = None,
                         gravity_m_s2: float | None = None, grid: FdmGrid = DEFAULT_GRID,
                         cavitation: str = "gumbel", feed: "BearingFeed | None | str" = "bearing",
                         rel_step: float = 1e-4, force_tol: float = 1e-8, lam_tol: float = 1e-9,
                         tol: float = _LIN_TOL, max_iter: int = 20000):
    """Static equilibrium of a floating ring bearing with both films by finite differences.

    The counterpart of :func:`frbenv.films.ring.ring_equilibrium` (same arguments and the same
    :class:`frbenv.films.ring.RingEquilibrium`): for a ring speed ratio λ each film is brought to its
    static equilibrium by Newton (:func:`film_equilibrium_fdm`), and λ is the root of the net
    torque on the ring (Brent, bracketed around the short-bearing ratio, to ``lam_tol``). K and
    C of both films come from central differences of the FDM force about the equilibrium (the
    linearisation by perturbation).

    Parameters
    ----------
    bearing, oil, speed_rpm, load_n, ring_speed_ratio, pressure_torque, viscosities_pa_s
        As in :func:`frbenv.films.ring.ring_equilibrium`.
    gravity_m_s2 : float, optional
        Gravity for the ring weight (default standard gravity).
    grid, cavitation
        FDM grid and cavitation model of both films (:func:`solve_film`).
    feed : BearingFeed, None or "bearing"
        Oil feed; "bearing" (default) takes ``bearing.feed`` (None: plain films, ambient lands).
        Supply pressures default to ``oil.inlet_pressure_pa``; with ``ring_centrifugal`` the
        inner supply is :func:`inner_supply_pressure_pa` at the ring speed. Ring holes are taken
        at ring angle 0 (the static problem freezes the ring's rotation).

    Returns
    -------
    frbenv.films.ring.RingEquilibrium
        ``evaluations`` counts film solves.
    """
    from scipy.optimize import brentq

    from frbenv.model.errors import ConvergenceError
    from frbenv.films.ring import RingEquilibrium, _ring_inputs, ring_equilibrium
    from frbenv.model.units import GRAVITY_M_S2

    g = GRAVITY_M_S2 if gravity_m_s2 is None else gravity_m_s2
    (ri, ci, li, ro, co, lo, omega, wx, wy, mui, muo, wr_y) = _ring_inputs(
        "ring_equilibrium_fdm", bearing, speed_rpm, load_n, oil, viscosities_pa_s, g)
    if isinstance(feed, str):
        if feed != "bearing":
            raise ValueError(f"feed must be a BearingFeed, None or 'bearing', got {feed!r}")
        feed = getattr(bearing, "feed", None)
    if feed is not None and not isinstance(feed, BearingFeed):
        raise TypeError(f"feed must be a BearingFeed or None, got {type(feed).__name__}")
    if ring_speed_ratio is not None:
        lam_fixed = float(ring_speed_ratio)
        if not (0.0 < lam_fixed <= 1.0):
            raise ValueError(f"ring_speed_ratio must be in (0, 1], got {ring_speed_ratio!r}")
    name = getattr(bearing, "name", "")
    a_in = np.array([wx, wy])
    a_out = np.array([wx, wy + wr_y])
    p_out = feed.supply_pa("outer", oil) if feed is not None else 0.0
    p_in0 = feed.supply_pa("inner", oil) if feed is not None else 0.0
    common = dict(grid=grid, cavitation=cavitation, tol=tol, max_iter=max_iter)
    opt_in = dict(common, feed=feed.inner if feed is not None else None)
    opt_out = dict(common, feed=feed.outer if feed is not None else None, supply_pressure_pa=p_out)

    # short-bearing equilibrium: Newton starts and the bracket of λ
    try:
        short = ring_equilibrium(bearing, oil, speed_rpm, (wx, wy), ring_speed_ratio=ring_speed_ratio,
                                 pressure_torque=pressure_torque, viscosities_pa_s=(mui, muo),
                                 gravity_m_s2=g, film_model="short")
        lam0 = short.ring_speed_ratio
        starts = [np.array([short.inner.x_m, short.inner.y_m]),
                  np.array([short.outer.x_m, short.outer.y_m])]
    except ConvergenceError:
        lam0 = 0.3 if ring_speed_ratio is None else lam_fixed
        starts = [np.zeros(2), np.zeros(2)]
    for k, (s, c) in enumerate(zip(starts, (ci, co))):
        e = math.hypot(*s) / c
        if e > 0.9 or e == 0.0:
            starts[k] = s * (0.9 / e) if e > 0.0 else np.array([0.0, -0.3 * c])
    count = [0]
    cache: dict[float, tuple] = {}

    def films(lam: float):
        if lam in cache:
            return cache[lam]
        wr = lam * omega
        p_in = p_in0
        if feed is not None and feed.inner is not None and feed.ring_centrifugal:
            p_in = inner_supply_pressure_pa(p_in0, wr, ro, ri, feed.oil_density_kg_m3)
        fi = _film(omega, wr, mui, ri, li, ci, dict(opt_in, supply_pressure_pa=p_in))
        fo = _film(wr, 0.0, muo, ro, lo, co, opt_out)
        qi, oi = _static(fi, a_in, starts[0].copy(), rel_step, force_tol, 60,
                         f"bearing {name!r} inner film at λ = {lam:.6f}")
        qo, oo = _static(fo, a_out, starts[1].copy(), rel_step, force_tol, 60,
                         f"bearing {name!r} outer film at λ = {lam:.6f}")
        count[0] += fi.evaluations + fo.evaluations
        starts[0], starts[1] = qi, qo
        tj_i, tb_i = oi[2], oi[3]
        tj_o = oo[2]
        if not pressure_torque:
            tb_i += 0.5 * (qi[0] * oi[1] - qi[1] * oi[0])
            tj_o += 0.5 * (qo[0] * oo[1] - qo[1] * oo[0])
        res = (tb_i + tj_o, fi, qi, oi, fo, qo, oo)
        cache[lam] = res
        return res

    if ring_speed_ratio is not None:
        lam = lam_fixed
    else:
        torque = lambda lam: films(lam)[0]          # noqa: E731
        lo_, hi_ = max(1e-4, 0.9 * lam0), min(1.0, 1.1 * lam0)
        t_lo, t_hi = torque(lo_), torque(hi_)
        for _ in range(12):
            if t_lo > 0.0 > t_hi:
                break
            if t_lo <= 0.0:
                if lo_ <= 1e-4:
                    raise ConvergenceError(
                        f"bearing {name!r} at {speed_rpm:g} rpm: no forward ring speed balances "
                        "the FDM film torques", last=np.array([lo_, t_lo]))
                lo_, t_lo = max(1e-4, 0.7 * lo_), torque(max(1e-4, 0.7 * lo_))
            if t_hi >= 0.0:
                if hi_ >= 1.0:
                    raise ConvergenceError(f"bearing {name!r} at {speed_rpm:g} rpm: ring torque > 0 "
                                           "at λ = 1", last=np.array([hi_, t_hi]))
                hi_, t_hi = min(1.0, 1.3 * hi_), torque(min(1.0, 1.3 * hi_))
        else:
            raise ConvergenceError(f"bearing {name!r} at {speed_rpm:g} rpm: no bracket of the ring "
                                   "speed ratio", last=np.array([lo_, hi_, t_lo, t_hi]))
        lam = float(brentq(torque, lo_, hi_, xtol=lam_tol, rtol=1e-12))
    _, fi, qi, oi, fo, qo, oo = films(lam)
    inner = _film_state_fdm(fi, qi, oi, a_in, pressure_torque, rel_step)
    outer = _film_state_fdm(fo, qo, oo, a_out, pressure_torque, rel_step)
    count[0] += 16
    ring = np.array([outer.x_m, outer.y_m])
    return RingEquilibrium(
        bearing=name, speed_rpm=float(speed_rpm), ring_speed_ratio=lam, ring_speed_rad_s=lam * omega,
        mu_inner_pa_s=mui, mu_outer_pa_s=muo, load_n=_frozen((wx, wy)),
        ring_weight_n=_frozen((0.0, wr_y)), inner=inner, outer=outer,
        journal_position_m=_frozen(ring + (inner.x_m, inner.y_m)), ring_position_m=_frozen(ring),
        pressure_torque=bool(pressure_torque), evaluations=int(count[0]))
