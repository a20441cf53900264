"""Finite-length Reynolds film by finite differences: the solver of the second film model
(``film_model="fdm"``; its equilibria are in `frbenv.films.fdm_ring`).

Same conventions and call shape as `frbenv.films.short.short_bearing_force`
(docs/architecture.md, docs/validation.md §1): the journal centre at (x, y) relative to the
bearing centre, moving at (ẋ, ẏ); journal surface spinning at Ω_j, bearing surface at Ω_b; h(θ) = c − x cosθ − y sinθ; the
force returned is the force of the film ON THE JOURNAL, F = −R ∫∫ p (cosθ, sinθ) dz dθ. Pressures
are gauge (ambient = 0).

Model (numerics in `frbenv.films.fdm_kernels`)::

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
the pressurised film (see `FilmSolution`). A natural extension is the Elrod–Adams
universal-variable scheme (Φ with p = Φ·g(Φ), upwinded Couette flux (ω̄R/2)·h(1 + (1−g)Φ) and a
Gauss–Seidel sweep with switch function g, Vijayaraghavan & Keith 1989); it needs the same grid and
column coefficients as here.

Oil supply: the supply pressure of a feed defaults to the oil's ``inlet_pressure_pa``. For the
inner film of a floating ring the oil reaches the ring bore through radial holes in the spinning
ring, whose centrifugal head lowers the supply (the paper's oil-starvation caution):

    p_supply,inner = max(0, p_supply − ½ ρ Ω_r² (R_o² − R_i²))

(`inner_supply_pressure_pa`; R_o, R_i the ring's outer and bore radii, Ω_r its spin).

Speed: the direct separable solve makes the Gümbel and full-film models exact in one pass for
films without holes; PSOR starts from it (cold) or from the previous field (``p0``, warm start in a
run-up). Numbers: benchmarks/bench_reynolds.py and benchmarks/RESULTS.md.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from frbenv.films import fdm_kernels as rk
from frbenv.films.state import frozen as _frozen
from frbenv.model.checks import integer, real
from frbenv.model.errors import ConvergenceError, InputError, InputTypeError
from frbenv.model.feed import (OIL_DENSITY_KG_M3, BearingFeed, Feed, bearing_feed_from_table,  # noqa: F401
                               check_bearing_feed, check_feed_geometry, feed_from_table, inner_supply_pressure_pa,
                               supply_pressure_pa)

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
    "make_grid",
    "new_buffers",
    "BearingFeed",
    "bearing_feed_from_table",
]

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
        integer(self.n_theta, "FdmGrid: n_theta", low=8)
        if integer(self.n_z, "FdmGrid: n_z") < 4 or self.n_z % 2:
            raise InputError(f"FdmGrid: n_z must be even and >= 4, got {self.n_z}")


#: Default grid: 48 × 12 (solved on 48 × 7 nodes with the mid-plane mirror).
DEFAULT_GRID = FdmGrid()


def _axial_operator(mode: int, n: int) -> np.ndarray:
    """T_z on unit spacing over the unknown axial levels (see fdm_kernels.direct_solve)."""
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
            raise InputError("FdmGrid(symmetric=False) models a groove as a line source: "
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
    """Packed float64 grid for `frbenv.films.fdm_kernels.fdm_film` (cached, read-only).

    ``tol``: (P)SOR stops when the largest update ≤ tol × the largest |p|. ``omega_sor``: SOR
    factor in (0, 2); None: the optimum of the constant-coefficient problem.
    """
    if not isinstance(grid, FdmGrid):
        raise InputTypeError(f"grid must be an FdmGrid, got {type(grid).__name__}")
    if feed is not None and not isinstance(feed, Feed):
        raise InputTypeError(f"feed must be a Feed or None, got {type(feed).__name__}")
    if cavitation not in CAVITATION_MODELS:
        raise InputError(f"cavitation must be one of {sorted(CAVITATION_MODELS)}, got {cavitation!r}")
    p_cav = real(cavitation_pressure_pa, "make_grid: cavitation_pressure_pa")
    tol = real(tol, "make_grid: tol", low=0.0, low_open=True)
    integer(max_iter, "make_grid: max_iter", low=1)
    if omega_sor is None:
        omega = 0.0
    else:
        omega = real(omega_sor, "make_grid: omega_sor", low=0.0, high=2.0, low_open=True, high_open=True)
    return _packed(int(grid.n_theta), int(grid.n_z), bool(grid.symmetric), feed,
                   CAVITATION_MODELS[cavitation], p_cav, tol, int(max_iter), omega)


def new_buffers(packed: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(p, work, mask) arrays for `frbenv.films.fdm_kernels.fdm_film` on ``packed``."""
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


def _film_args(x, y, vx, vy, omega_journal, omega_bearing, mu, radius, length, clearance):
    where = "reynolds film"
    vals = [real(v, f"{where}: {k}") for k, v in (("x", x), ("y", y), ("vx", vx), ("vy", vy),
                                                  ("omega_journal", omega_journal),
                                                  ("omega_bearing", omega_bearing))]
    vals += [real(v, f"{where}: {k}", low=0.0, low_open=True)
             for k, v in (("mu", mu), ("radius", radius), ("length", length), ("clearance", clearance))]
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
        As in `frbenv.films.short.short_bearing_force` (m, m/s, rad/s, Pa s, m).
    grid : FdmGrid
        Finite-difference grid (default 48 × 12, mid-plane mirror).
    feed : Feed, optional
        Oil feed at the mid-plane (holes or groove); None: ambient lands only (plain film).
    supply_pressure_pa : float, optional
        Gauge supply pressure, Pa; default ``feed.pressure_pa`` (0 when that is None: give the
        oil's inlet pressure through `supply_pressure_pa`). Use
        `inner_supply_pressure_pa` for the centrifugal head of a ring's feed holes.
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
        Raise `frbenv.model.errors.ConvergenceError` if (P)SOR reaches ``max_iter``.

    Returns
    -------
    FilmSolution
        Force on the journal, torques on journal and bearing surfaces (N m, + from +x toward +y),
        power loss, side leakage and feed flows, pressure field, iterations.
    """
    args = _film_args(x, y, vx, vy, omega_journal, omega_bearing, mu, radius, length, clearance)
    if not math.hypot(args[0], args[1]) < args[9]:
        raise InputError(f"solve_film: eccentricity ratio must be < 1 (the film closes), got "
                         f"{math.hypot(args[0], args[1]) / args[9]!r}")
    check_feed_geometry(feed, args[8], args[7])
    packed = make_grid(grid, feed, cavitation=cavitation,
                       cavitation_pressure_pa=cavitation_pressure_pa, tol=tol, max_iter=max_iter,
                       omega_sor=omega_sor)
    ps = float(feed.pressure_pa or 0.0) if feed is not None else 0.0
    if supply_pressure_pa is not None:
        ps = real(supply_pressure_pa, "solve_film: supply_pressure_pa", low=0.0)
    fa = real(feed_angle_rad, "solve_film: feed_angle_rad")
    p, work, mask = new_buffers(packed)
    warm = p0 is not None
    if warm:
        a = np.asarray(p0, dtype=float)
        if a.shape != p.shape:
            raise InputError(f"p0 must have the grid's shape {p.shape}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise InputError("p0 must be finite")
        p[...] = a
    fx, fy, tj, tb, qs, qf, it, status = rk.fdm_film(*args, ps, fa, warm, packed, p, work, mask)
    if status == rk.BAD_INPUT:      # pragma: no cover - inputs are checked above
        raise InputError("reynolds film: non-finite input")
    if status == rk.NOT_CONVERGED and raise_on_fail:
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
    """(fx, fy) of `solve_film`, N: the drop-in for ``short_bearing_force``."""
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
            ps = real(supply_pressure_pa, "reynolds: supply_pressure_pa", low=0.0)
        self.ps = ps
        self.fa = real(feed_angle_rad, "reynolds: feed_angle_rad")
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
        raise InputTypeError(f"unknown film option(s) {sorted(unknown)}; allowed: {sorted(opts)}")
    opts.update(options)
    where = "reynolds film"
    wj = real(omega_journal, f"{where}: omega_journal")
    wb = real(omega_bearing, f"{where}: omega_bearing")
    mu, radius, length, clearance = (real(v, f"{where}: {k}", low=0.0, low_open=True) for k, v in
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
    through ``options``, which are those of `solve_film` except ``p0``).
    """
    x, y, vx, vy = (real(v, f"fdm_force_jacobian: {k}") for k, v in
                    (("x", x), ("y", y), ("vx", vx), ("vy", vy)))
    rel_step = real(rel_step, "fdm_force_jacobian: rel_step", low=0.0, low_open=True)
    f = _film(omega_journal, omega_bearing, mu, radius, length, clearance, options)
    out = f.set_base(x, y, vx, vy)
    dq, dv = f.jacobian(x, y, vx, vy, rel_step)
    return np.array([out[0], out[1]]), dq, dv


def film_coefficients_fdm(x_m: float, y_m: float, omega_journal: float, omega_bearing: float,
                          mu: float, radius: float, length: float, clearance: float, *,
                          rel_step: float = 1e-4, **options) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and damping of the FDM film about a static journal position.

    The counterpart of `frbenv.films.short_ring.film_coefficients`: ΔF = −K Δq − C Δq̇ at (x, y) with
    the journal at rest, K = −∂F/∂q, C = −∂F/∂q̇ by central differences (see
    `fdm_force_jacobian`).

    Returns
    -------
    stiffness_n_m, damping_ns_m : numpy.ndarray
        (2, 2) each, [[·xx, ·xy], [·yx, ·yy]].
    """
    x, y = real(x_m, "film_coefficients_fdm: x_m"), real(y_m, "film_coefficients_fdm: y_m")
    eps = math.hypot(x, y) / real(clearance, "film_coefficients_fdm: clearance", low=0.0, low_open=True)
    if not eps < 1.0:
        raise InputError(f"eccentricity must be < 1 for film coefficients, got {eps!r}")
    _, dq, dv = fdm_force_jacobian(x, y, 0.0, 0.0, omega_journal, omega_bearing, mu, radius,
                                   length, clearance, rel_step=rel_step, **options)
    return -dq, -dv
