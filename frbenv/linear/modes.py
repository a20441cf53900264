"""Linear modal and stability analysis: damped modes, log decrement, whirl, mode labels, Campbell.

The eigenproblem (λ²M + λ(C + ΩG) + K)u = 0 is solved in first-order form. Log decrement of a mode
λ = σ + iω (ω > 0): δ = −2πσ/ω, negative = unstable (docs/architecture.md (conventions)). Whirl is read from the orbit
sense of the eigenvector (forward = the sense of rotation, +x toward +y).
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from frbenv.infra.threads import blas_limit
from frbenv.linear.labels import (BENDING_RESIDUAL, RING_ENERGY_SHARE, UNDAMPED_LOGDEC, UndampedModeWarning,
                                  damping_logdec, energy_families, label_geometry, label_modes, mode_station,
                                  undamped_local, whirl_direction)
from frbenv.model.checks import integer, real
from frbenv.model.design import Design
from frbenv.rotor import DOF_PER_NODE
from frbenv.model.units import RAD_S_TO_HZ, RPM_TO_RAD_S

if TYPE_CHECKING:  # pragma: no cover
    from frbenv.linear.points import PointMetrics
    from frbenv.linear.system import LinearModel

SHAPES = ("cylindrical", "conical", "bending", "ring")   # mode families (frbenv.linear.labels)
__all__ = ["BENDING_RESIDUAL", "RING_ENERGY_SHARE", "SHAPES", "UNDAMPED_LOGDEC", "Campbell", "LogDecMap", "Stability",
           "UndampedModeWarning", "campbell", "damped_modes", "label_geometry", "label_modes", "logdec", "logdec_map",
           "modal", "stability", "warm_up", "whirl_direction"]


@dataclass(frozen=True)
class Stability:
    """Damped modes (ω > 0) of one design at one speed, sorted by frequency (arrays: one per mode).

    Attributes
    ----------
    speed_rpm : float
    eigenvalues, frequency_hz, logdec : ndarray
        λ = σ + iω (1/s), ω/2π (Hz) and the log decrement δ = −2πσ/ω (< 0: unstable).
    vectors : ndarray (n_dof, n_modes) of complex
        ``vectors[:, j]``: the displacement part of mode j over all DOFs (shaft DOFs in the order of
        docs/architecture.md (conventions), then each ring's [x, y]), unit largest shaft translation.
    shape, family : ndarray of str
        Two labellings (`SHAPES`): ``shape``, the linear screen's (the point metrics' per-family
        minima, the compiled screen's; frbenv.linear.labels.label_modes), and ``family``, the one
        reports print, from the modal energy distribution (frbenv.linear.labels.energy_families:
        the shaft's share of the restoring energy ``shaft_strain_share``, the flexible share of the
        shaft's kinetic energy ``flex_share``, the tilt's share of its rigid-body part ``tilt_share``).
        ``families`` is ``family``, or ``shape`` where it was not computed.
    whirl, ring, station : ndarray of str
        "forward" or "backward"; the bearing of a ring mode; where an undamped local mode moves most.
    band_hz : (float, float) or None
        The band of ``min_logdec``, Hz; None: (1 Hz, running speed].
    equilibria : tuple of RingEquilibrium
        One per floating ring bearing.
    damping_logdec, undamped : ndarray
        δ_C (the damping matrix's log dec of the shape); undamped local: |δ|, δ_C < ``UNDAMPED_LOGDEC``.
    """

    speed_rpm: float
    eigenvalues: np.ndarray      # complex, 1/s
    frequency_hz: np.ndarray     # damped natural frequency ω/2π
    logdec: np.ndarray           # δ = −2πσ/ω
    whirl: np.ndarray            # "forward" | "backward"
    shape: np.ndarray            # "cylindrical" | "conical" | "bending" | "ring"
    vectors: np.ndarray          # complex (n_dof, n_modes)
    ring: np.ndarray = field(default_factory=lambda: np.array([], dtype=object))  # bearing name of ring modes, else ""
    band_hz: tuple[float, float] | None = None   # modes counted by min_logdec; None: (1 Hz, running speed]
    equilibria: tuple = ()       # FRB equilibria used (frbenv.films.ring.RingEquilibrium), one per FRB
    damping_logdec: np.ndarray = field(default_factory=lambda: np.array([]))  # δ_C (frbenv.linear.labels)
    undamped: np.ndarray = field(default_factory=lambda: np.array([], dtype=bool))  # undamped local modes
    station: np.ndarray = field(default_factory=lambda: np.array([], dtype=object))  # undamped modes: where they move most
    family: np.ndarray = field(default_factory=lambda: np.array([], dtype=object))   # energy family (reports)
    shaft_strain_share: np.ndarray = field(default_factory=lambda: np.array([]))   # shaft's share of restoring energy
    flex_share: np.ndarray = field(default_factory=lambda: np.array([]))           # flexible share of shaft KE
    tilt_share: np.ndarray = field(default_factory=lambda: np.array([]))           # tilt's share of rigid-body KE

    @property
    def families(self) -> np.ndarray:
        """The energy family of each mode (``family``), ``shape`` where it was not computed."""
        return self.family if self.family.size == self.shape.size else self.shape

    @property
    def speed_hz(self) -> float:
        return self.speed_rpm / 60.0

    @property
    def band(self) -> tuple[float, float]:
        return self.band_hz if self.band_hz is not None else (1.0, max(self.speed_hz, 1.0))

    def in_band(self) -> np.ndarray:
        lo, hi = self.band
        return (self.frequency_hz > lo) & (self.frequency_hz <= hi)

    @property
    def min_logdec(self) -> float:
        """Smallest log decrement of the modes inside the band (nan-free: +inf if none)."""
        inside = self.in_band()
        return float(self.logdec[inside].min()) if inside.any() else math.inf

    def _undamped(self) -> np.ndarray:
        return self.undamped if self.undamped.size == self.logdec.size else np.zeros(self.logdec.size, bool)

    def damped_min_logdec(self, include_undamped: bool = False) -> float:
        """``min_logdec`` without the undamped local modes (frbenv.linear.labels) unless
        ``include_undamped`` (+inf if none is left). ``min_logdec`` itself is the linear screen's
        (maps, environments), over every mode in the band."""
        inside = self.in_band() & (include_undamped | ~self._undamped())
        return float(self.logdec[inside].min()) if inside.any() else math.inf

    def undamped_modes(self, in_band: bool = True) -> list[dict]:
        """The undamped local modes (in the band, or all listed): frequency (Hz), log dec, whirl,
        family (the energy family) and station."""
        sel = self._undamped() & (self.in_band() if in_band else True)
        return [{"frequency_hz": float(self.frequency_hz[j]), "logdec": float(self.logdec[j]),
                 "damping_logdec": float(self.damping_logdec[j]), "whirl": str(self.whirl[j]),
                 "shape": str(self.families[j]), "station": str(self.station[j]) if self.station.size else ""}
                for j in np.flatnonzero(sel)]

    @property
    def least_stable(self) -> int:
        """Index of the mode giving ``min_logdec`` (−1 if the band holds no mode)."""
        inside = np.flatnonzero(self.in_band())
        return int(inside[np.argmin(self.logdec[inside])]) if inside.size else -1

    def min_logdec_by_family(self) -> dict[str, float]:
        """Minimum log dec per mode family inside the band (families absent there are left out)."""
        inside = self.in_band()
        out = {}
        for family in SHAPES:
            sel = inside & (self.shape == family)
            if sel.any():
                out[family] = float(self.logdec[sel].min())
        return out

    def to_json_dict(self) -> dict:
        """The layout of ``frb modal --json`` (docs/architecture.md (public API)): ``shape`` is the
        energy family, ``screen_shape`` the linear screen's label, with the two energy shares."""
        modes = []
        fam = self.families
        for j in range(len(self.eigenvalues)):
            mode = {"frequency_hz": float(self.frequency_hz[j]), "logdec": float(self.logdec[j]),
                    "eigenvalue": [float(self.eigenvalues[j].real), float(self.eigenvalues[j].imag)],
                    "whirl": str(self.whirl[j]), "shape": str(fam[j]), "screen_shape": str(self.shape[j])}
            if self.shaft_strain_share.size:
                mode["shaft_strain_share"] = float(self.shaft_strain_share[j])
                mode["flex_share"] = float(self.flex_share[j])
                mode["tilt_share"] = float(self.tilt_share[j])
            if self.ring.size and self.ring[j]:
                mode["ring"] = str(self.ring[j])
            if self.undamped.size:
                mode["damping_logdec"] = float(self.damping_logdec[j])
                mode["undamped_local"] = bool(self.undamped[j])
                if self.undamped[j]:
                    mode["station"] = str(self.station[j])
            modes.append(mode)
        bearings = [{"bearing": e.bearing, "ring_speed_ratio": float(e.ring_speed_ratio),
                     "inner_eccentricity": float(e.inner.eccentricity), "outer_eccentricity": float(e.outer.eccentricity),
                     "static_load_n": [float(v) for v in e.load_n]} for e in self.equilibria]
        return {"speed_rpm": float(self.speed_rpm), "modes": modes, "floating_ring_bearings": bearings}


# --------------------------------------------------------------------------------------------
# eigen-solution
# --------------------------------------------------------------------------------------------
def _single_blas_thread(fn):
    """Run ``fn`` with one BLAS/LAPACK thread (`frbenv.infra.threads.blas_limit`).

    Threaded BLAS gains nothing on matrices this small (≤ a few hundred rows) and loses badly
    when the cores are busy (measured per baseline FRB point under a load of 7 on 2 cores:
    155 ms with two OpenBLAS threads, 14 ms with one); the limit costs about 50 µs per call, and
    nothing inside a batch, which holds it for the whole batch.
    """
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with blas_limit(1):
            return fn(*args, **kwargs)
    return wrapper


def damped_modes(M: np.ndarray, C: np.ndarray, K: np.ndarray, *, vectors: bool = True,
                 max_frequency_hz: float = math.inf) -> tuple[np.ndarray, np.ndarray | None]:
    """Eigenvalues with ω > 0 (sorted by ω) and displacement eigenvectors of M q̈ + C q̇ + K q = 0."""
    # The state matrix and its eigen-solve as the compiled points do them (frbenv.linear.lapack: SciPy's
    # LAPACK through their own binding): one computation with them, bit for bit, on any wheels, and
    # without the GIL, so linear points run in parallel on threads (frbenv.linear.batch).
    from frbenv.linear.lapack import eig, state_matrix
    n = M.shape[0]
    lam, V = eig(state_matrix(M, C, K), vectors=vectors)
    lam = lam.astype(complex, copy=False)
    if V is not None:
        V = V.astype(complex, copy=False)
    if not np.all(np.isfinite(lam)):
        raise ArithmeticError("non-finite eigenvalues: the system matrices are not finite")
    keep = (lam.imag > 1e-6 * np.maximum(1.0, np.abs(lam))) & (lam.imag * RAD_S_TO_HZ <= max_frequency_hz)
    order = np.argsort(lam.imag[keep])
    lam = lam[keep][order]
    if V is not None:
        V = V[:n, keep][:, order]
    return lam, V


def logdec(eigenvalues: np.ndarray) -> np.ndarray:
    """δ = −2πσ/ω of eigenvalues σ + iω (ω > 0)."""
    return -2.0 * np.pi * eigenvalues.real / eigenvalues.imag


def _normalise(vectors: np.ndarray, n_shaft: int) -> np.ndarray:
    trans = np.concatenate([np.arange(0, n_shaft, 4), np.arange(1, n_shaft, 4)])
    scale = vectors[trans][np.argmax(np.abs(vectors[trans]), axis=0), np.arange(vectors.shape[1])]
    return vectors / np.where(np.abs(scale) > 0, scale, 1.0)


def _check_speed(speed_rpm: float) -> float:
    return real(speed_rpm, "speed_rpm", low=0.0)


@_single_blas_thread
def modal(design: Design, speed_rpm: float, *, band_hz: tuple[float, float] | None = None,
          max_frequency_hz: float = math.inf, pressure_torque: bool = True) -> Stability:
    """Damped modes of the rotor on its bearings at ``speed_rpm`` (linear bearings, and floating
    rings on their linearised films); `stability` on the full (unreduced) FE model.
    ``pressure_torque``: as `frbenv.linear.system.LinearModel`'s."""
    from frbenv.linear.system import LinearModel
    return stability(design, speed_rpm, band_hz=band_hz, max_frequency_hz=max_frequency_hz,
                     model=LinearModel(reduce=False, pressure_torque=_bool(pressure_torque, "pressure_torque")))


def _bool(value, name: str) -> bool:
    """``value`` if it is a bool (NumPy's too); InputTypeError naming ``name`` otherwise."""
    from frbenv.model.errors import InputTypeError
    if type(value).__name__ not in ("bool", "bool_"):
        raise InputTypeError(f"{name} must be a bool, got {type(value).__name__} {value!r}")
    return bool(value)


def _solve(design, speed_rpm, M, C, K, E, node_z_m, band_hz, max_frequency_hz, equilibria=(),
           rotor=None) -> Stability:
    lam, Vr = damped_modes(M, C, K, max_frequency_hz=max_frequency_hz)
    n_shaft = DOF_PER_NODE * len(node_z_m)
    V = _normalise(E @ Vr, n_shaft)
    whirl = whirl_direction(V, len(node_z_m))
    shape, ring = label_modes(V, whirl, design, node_z_m, Vr, M)
    family = share = flex = tilt = np.array([])
    if rotor is not None:
        family, share, flex, tilt = energy_families(lam, Vr, E, M, K, rotor, node_z_m, speed_rpm * RPM_TO_RAD_S,
                                              len(design.floating_ring_bearings))
    ld, ld_c = logdec(lam), damping_logdec(lam, Vr, M, C)
    undamped = undamped_local(ld, ld_c)
    station = np.full(V.shape[1], "", dtype=object)
    for j in np.flatnonzero(undamped):          # only these are reported by station
        station[j] = mode_station(design, V[:, j], node_z_m)
    return Stability(speed_rpm=speed_rpm, eigenvalues=lam, frequency_hz=lam.imag * RAD_S_TO_HZ,
                     logdec=ld, whirl=whirl, shape=shape, vectors=V, ring=ring,
                     band_hz=band_hz, equilibria=tuple(equilibria), damping_logdec=ld_c,
                     undamped=undamped, station=station, family=family, shaft_strain_share=share,
                     flex_share=flex, tilt_share=tilt)


@_single_blas_thread
def stability(design: Design, speed_rpm: float, *, band_hz: tuple[float, float] | None = None,
              max_frequency_hz: float = math.inf, model=None, frozen=None) -> Stability:
    """Linear stability of the rotor–bearing system at ``speed_rpm``.

    Floating ring bearings enter as ring masses on their linearised films at the equilibrium of
    that speed (see `frbenv.linear.system` for the model and its switches ``model``).
    ``frozen`` (from `frbenv.linear.system.prepare`) skips the speed-independent assembly.

    Examples
    --------
    >>> from frbenv import load_design
    >>> s = stability(load_design(), speed_rpm=220_000)
    >>> round(s.min_logdec, 2), str(s.shape[s.least_stable]), str(s.whirl[s.least_stable])
    (-2.86, 'cylindrical', 'forward')
    """
    from frbenv.linear.system import LinearModel, prepare, system_matrices
    speed_rpm = _check_speed(speed_rpm)
    model = model or LinearModel()
    frozen = frozen or prepare(design, model)
    M, C, K, E, node_z_m, equilibria = system_matrices(design, speed_rpm, model, frozen)
    return _solve(design, speed_rpm, M, C, K, E, node_z_m, band_hz, max_frequency_hz, equilibria, frozen.rotor)


# --------------------------------------------------------------------------------------------
# Campbell diagram
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Campbell:
    """Modes over a speed sweep; arrays are (n_speeds, n_modes), padded with NaN where absent.

    Attributes
    ----------
    speed_rpm : ndarray (n_speeds,)
    frequency_hz, logdec : ndarray
        Damped natural frequency (Hz) and log decrement of the modes by frequency rank.
    whirl, shape : ndarray of str
        "forward" or "backward", and the energy family ("" where absent).
    undamped, station : ndarray or None
        Undamped local modes (bool) and where they move most (str); None: not known.
    """

    speed_rpm: np.ndarray
    frequency_hz: np.ndarray
    logdec: np.ndarray
    whirl: np.ndarray
    shape: np.ndarray
    undamped: np.ndarray | None = None    # bool: undamped local modes (frbenv.linear.labels); None: not known
    station: np.ndarray | None = None     # str: where each undamped mode moves most, else ""

    def _undamped(self) -> np.ndarray:
        return np.zeros(self.logdec.shape, bool) if self.undamped is None else self.undamped

    def undamped_modes(self) -> list[dict]:
        """Each mode line (by frequency rank) that is undamped local at some speed: its frequency
        range (Hz), speed range (rpm), largest |log dec| there and station."""
        out = []
        und = self._undamped()
        for j in range(und.shape[1]):
            rows = np.flatnonzero(und[:, j])
            if rows.size:
                f = self.frequency_hz[rows, j]
                out.append({"mode": j, "frequency_hz": float(np.median(f)),
                            "frequency_range_hz": [float(f.min()), float(f.max())],
                            "speed_range_rpm": [float(self.speed_rpm[rows[0]]), float(self.speed_rpm[rows[-1]])],
                            "logdec": float(np.max(np.abs(self.logdec[rows, j]))),
                            "station": str(self.station[rows[0], j]) if self.station is not None else ""})
        merged: list[dict] = []       # one physical mode over two frequency ranks (lines swap at crossings)
        for m in sorted(out, key=lambda m: m["frequency_range_hz"][0]):
            o = next((p for p in merged if p["station"] == m["station"]
                      and m["frequency_range_hz"][0] <= 1.05 * p["frequency_range_hz"][1]
                      and p["frequency_range_hz"][0] <= 1.05 * m["frequency_range_hz"][1]), None)
            if o is None:
                merged.append(m)
                continue
            o["frequency_range_hz"] = [min(o["frequency_range_hz"][0], m["frequency_range_hz"][0]),
                                       max(o["frequency_range_hz"][1], m["frequency_range_hz"][1])]
            o["speed_range_rpm"] = [min(o["speed_range_rpm"][0], m["speed_range_rpm"][0]),
                                    max(o["speed_range_rpm"][1], m["speed_range_rpm"][1])]
            o["logdec"] = max(o["logdec"], m["logdec"])
        return merged

    def critical_speeds(self, order: float = 1.0) -> list[dict]:
        """Crossings of each mode line (by frequency rank) with the ``order``×speed line;
        ``excited_by_unbalance``: a forward mode at the 1X line (unbalance forcing whirls forward, so a
        backward crossing is no resonance of the unbalance response of an isotropic rotor)."""
        out = []
        excitation = order * self.speed_rpm / 60.0
        for j in range(self.frequency_hz.shape[1]):
            f = self.frequency_hz[:, j]
            d = f - excitation
            for i in range(len(d) - 1):
                if np.isfinite(d[i]) and np.isfinite(d[i + 1]) and d[i] > 0 >= d[i + 1]:
                    t = d[i] / (d[i] - d[i + 1])
                    rpm = self.speed_rpm[i] + t * (self.speed_rpm[i + 1] - self.speed_rpm[i])
                    out.append({"mode": j, "speed_rpm": float(rpm), "frequency_hz": float(rpm / 60.0 * order),
                                "whirl": str(self.whirl[i, j]), "shape": str(self.shape[i, j]),
                                "logdec": float(self.logdec[i, j] + t * (self.logdec[i + 1, j] - self.logdec[i, j])),
                                "undamped_local": bool(self._undamped()[i, j] or self._undamped()[i + 1, j]),
                                "excited_by_unbalance": bool(order == 1.0 and str(self.whirl[i, j]) == "forward")})
        return sorted(out, key=lambda c: c["speed_rpm"])

    def onset_speeds(self, include_undamped: bool = False) -> dict[str, float]:
        """Lowest speed at which each mode family has a negative log dec (linear interpolation);
        the undamped local modes left out unless ``include_undamped`` (`undamped_modes`)."""
        out: dict[str, float] = {}
        counted = np.ones(self.logdec.shape, bool) if include_undamped else ~self._undamped()
        for family in SHAPES:
            ld = np.where((self.shape == family) & counted, self.logdec, np.inf)
            worst = np.min(ld, axis=1)
            for i in range(len(worst)):
                if worst[i] < 0:
                    if i == 0 or not np.isfinite(worst[i - 1]):
                        out[family] = float(self.speed_rpm[i])
                    else:
                        t = worst[i - 1] / (worst[i - 1] - worst[i])
                        out[family] = float(self.speed_rpm[i - 1] + t * (self.speed_rpm[i] - self.speed_rpm[i - 1]))
                    break
        return out

    def to_csv(self, path) -> None:
        """Long format: speed_rpm, mode, frequency_hz, logdec, whirl, shape, undamped_local (0/1)."""
        und = self._undamped()
        with open(path, "w", encoding="utf-8") as f:
            f.write("speed_rpm,mode,frequency_hz,logdec,whirl,shape,undamped_local\n")
            for i, s in enumerate(self.speed_rpm):
                for j in range(self.frequency_hz.shape[1]):
                    if np.isfinite(self.frequency_hz[i, j]):
                        f.write(f"{s:.6g},{j},{self.frequency_hz[i, j]:.9g},{self.logdec[i, j]:.9g},"
                                f"{self.whirl[i, j]},{self.shape[i, j]},{int(und[i, j])}\n")


def campbell(design: Design, speeds_rpm: ArrayLike, *, n_modes: int = 12, max_frequency_hz: float = math.inf,
             progress: bool = False, pressure_torque: bool = True) -> Campbell:
    """Modes at each speed of ``speeds_rpm`` (the lowest ``n_modes`` by damped frequency), with
    their energy family (``Stability.family``) as ``shape``; ``pressure_torque`` as `modal`'s."""
    integer(n_modes, "n_modes", low=1)
    speeds = np.asarray(speeds_rpm, dtype=float)
    if speeds.ndim != 1 or speeds.size < 2:
        raise ValueError("speeds_rpm must be a 1-D sequence of at least two speeds")
    f = np.full((speeds.size, n_modes), np.nan)
    ld = np.full((speeds.size, n_modes), np.nan)
    wh = np.full((speeds.size, n_modes), "", dtype=object)
    sh = np.full((speeds.size, n_modes), "", dtype=object)
    und = np.zeros((speeds.size, n_modes), bool)
    st = np.full((speeds.size, n_modes), "", dtype=object)
    it = speeds
    if progress:
        from tqdm import tqdm
        it = tqdm(speeds, desc="campbell", unit="speed")
    for i, s in enumerate(it):
        m = modal(design, float(s), max_frequency_hz=max_frequency_hz, pressure_torque=pressure_torque)
        k = min(n_modes, len(m.eigenvalues))
        f[i, :k], ld[i, :k] = m.frequency_hz[:k], m.logdec[:k]
        wh[i, :k], sh[i, :k] = m.whirl[:k], m.families[:k]     # the energy family: what the reports print
        und[i, :k], st[i, :k] = m.undamped[:k], m.station[:k]
    return Campbell(speed_rpm=speeds, frequency_hz=f, logdec=ld, whirl=wh, shape=sh, undamped=und, station=st)


# --------------------------------------------------------------------------------------------
# log-decrement maps
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class LogDecMap:
    """Minimum log decrement over a grid of two design parameters at one speed.

    Arrays are indexed ``[i, j]`` = (``x[i]``, ``y[j]``); for the default axes x = ``inner`` and
    y = ``outer`` clearance multipliers (so ``min_logdec[len(inner), len(outer)]``).

    Attributes
    ----------
    x_name, y_name, design_name, design_hash : str
    x, y : ndarray
        The axes; ``inner`` and ``outer`` by name.
    speed_rpm, wall_s : float
    min_logdec, limiting_family, limiting_frequency_hz, power_loss_w : ndarray (nx, ny)
        Least log dec, its mode's family and frequency (Hz), friction power of all films (W).
    family_min_logdec : dict
        ``{family: (nx, ny)}``, +inf where the family has no mode in the band.
    """

    x_name: str
    y_name: str
    x: np.ndarray
    y: np.ndarray
    speed_rpm: float
    min_logdec: np.ndarray                  # (nx, ny)
    family_min_logdec: dict                 # family -> (nx, ny), +inf where the family has no mode in band
    limiting_family: np.ndarray             # (nx, ny) str
    limiting_frequency_hz: np.ndarray       # (nx, ny)
    power_loss_w: np.ndarray                # (nx, ny) friction power of all films at speed_rpm
    design_name: str = ""
    design_hash: str = ""
    wall_s: float = 0.0

    @property
    def inner(self) -> np.ndarray:
        return self._axis("inner")

    @property
    def outer(self) -> np.ndarray:
        return self._axis("outer")

    def _axis(self, name: str) -> np.ndarray:
        if self.x_name == name:
            return self.x
        if self.y_name == name:
            return self.y
        raise AttributeError(f"this map's axes are {self.x_name!r} and {self.y_name!r}")

    @property
    def best(self) -> dict:
        """The grid point of largest min log dec: {x_name, y_name, value, family, frequency_hz}."""
        i, j = np.unravel_index(int(np.argmax(self.min_logdec)), self.min_logdec.shape)
        return {self.x_name: float(self.x[i]), self.y_name: float(self.y[j]),
                "value": float(self.min_logdec[i, j]), "family": str(self.limiting_family[i, j]),
                "frequency_hz": float(self.limiting_frequency_hz[i, j]),
                "power_loss_w": float(self.power_loss_w[i, j])}

    def summary(self) -> dict:
        fams, counts = np.unique(self.limiting_family.astype(str), return_counts=True)
        return {"design": self.design_name, "design_hash": self.design_hash, "speed_rpm": self.speed_rpm,
                "axes": {self.x_name: [float(self.x[0]), float(self.x[-1]), len(self.x)],
                         self.y_name: [float(self.y[0]), float(self.y[-1]), len(self.y)]},
                "best": self.best, "worst": float(self.min_logdec.min()),
                "stable_fraction": float(np.mean(self.min_logdec > 0)),
                "limiting_family_share": {str(f): float(c) / self.min_logdec.size for f, c in zip(fams, counts)},
                "wall_s": self.wall_s}

    def save(self, path) -> None:
        """NPZ with every array (family maps as ``family_<name>``)."""
        np.savez(path, x_name=self.x_name, y_name=self.y_name, x=self.x, y=self.y, speed_rpm=self.speed_rpm,
                 min_logdec=self.min_logdec, limiting_family=self.limiting_family.astype(str),
                 limiting_frequency_hz=self.limiting_frequency_hz, power_loss_w=self.power_loss_w,
                 design_name=self.design_name, design_hash=self.design_hash, wall_s=self.wall_s,
                 **{f"family_{k}": v for k, v in self.family_min_logdec.items()},
                 **({"inner": self.inner, "outer": self.outer}
                    if {self.x_name, self.y_name} == {"inner", "outer"} else {}))

    @classmethod
    def load(cls, path) -> "LogDecMap":
        with np.load(path, allow_pickle=False) as z:
            fam = {k[len("family_"):]: z[k] for k in z.files if k.startswith("family_")}
            return cls(x_name=str(z["x_name"]), y_name=str(z["y_name"]), x=z["x"], y=z["y"],
                       speed_rpm=float(z["speed_rpm"]), min_logdec=z["min_logdec"], family_min_logdec=fam,
                       limiting_family=z["limiting_family"].astype(object),
                       limiting_frequency_hz=z["limiting_frequency_hz"], power_loss_w=z["power_loss_w"],
                       design_name=str(z["design_name"]), design_hash=str(z["design_hash"]),
                       wall_s=float(z["wall_s"]))

    def to_csv(self, path) -> None:
        families = sorted(self.family_min_logdec)
        with open(path, "w", encoding="utf-8") as f:
            f.write(",".join([self.x_name, self.y_name, "min_logdec", "limiting_family", "limiting_frequency_hz",
                              "power_loss_w"] + [f"min_logdec_{k}" for k in families]) + "\n")
            for i, xv in enumerate(self.x):
                for j, yv in enumerate(self.y):
                    row = [f"{xv:.6g}", f"{yv:.6g}", f"{self.min_logdec[i, j]:.8g}", str(self.limiting_family[i, j]),
                           f"{self.limiting_frequency_hz[i, j]:.6g}", f"{self.power_loss_w[i, j]:.6g}"]
                    row += [f"{self.family_min_logdec[k][i, j]:.8g}" for k in families]
                    f.write(",".join(row) + "\n")


def _map_row(task) -> list[PointMetrics]:
    """A map row, its points on threads (frbenv.linear.batch; one thread inside worker processes)."""
    design, x_name, y_name, xv, ys, speed_rpm, band_hz, model, threads = task
    from frbenv.linear.batch import screen_batch
    return screen_batch(design, [{x_name: xv, y_name: float(yv)} for yv in ys], speed_rpm, band_hz=band_hz,
                        model=model, threads=threads)


def _map_in_process(design, x_name, y_name, x, ys, speed_rpm, band_hz, model, threads, progress, desc):
    """The map's rows from one `frbenv.linear.batch.screen_batch` of all its points (no
    barrier at the end of each row)."""
    from frbenv.linear.batch import screen_batch
    values = [{x_name: float(xv), y_name: float(yv)} for xv in x for yv in ys]
    from frbenv.infra.parallel import progress_bar
    with progress_bar(len(values), desc, bool(progress)) as bar:
        flat = screen_batch(design, values, speed_rpm, band_hz=band_hz, model=model, threads=threads,
                            progress=bar.update)
    return [flat[i * len(ys):(i + 1) * len(ys)] for i in range(len(x))]


def _map_row_records(task) -> list[dict]:
    """`_map_row` as JSON-able records (for the evaluation store)."""
    import dataclasses as _dc
    return [_dc.asdict(p) for p in _map_row(task)]


def warm_up() -> None:
    """Compile (or load from cache) the numba kernels of the linear screen once in this process:
    the film kernels and the compiled point (frbenv.linear.point_kernel)."""
    from frbenv.linear.points import evaluate_point
    from frbenv.model.design import load_design
    d = load_design()
    stability(d, 0.5 * d.max_speed_rpm)
    evaluate_point(d, {}, 0.5 * d.max_speed_rpm)


def logdec_map(design: Design, inner: ArrayLike | None = None, outer: ArrayLike | None = None,
               speed_rpm: float | None = None, *, x_name: str = "inner", y_name: str = "outer",
               x: ArrayLike | None = None, y: ArrayLike | None = None, band_hz: tuple[float, float] | None = None,
               model: LinearModel | None = None, workers: int | None = None, dask: Any = None,
               progress: bool = False, store: Any = None, campaign: str | None = None,
               threads: int | None = None) -> LogDecMap:
    """Minimum log dec over a grid of two design parameters (default: inner × outer clearance
    multipliers) at ``speed_rpm`` (default: the design's top speed).

    ``workers`` > 1 runs rows in worker processes (one BLAS thread each); ``dask`` = "local" or a
    scheduler address runs them on Dask (frbenv.infra.parallel). ``store`` (a path or an
    `frbenv.infra.store.EvaluationStore`) persists every point as its row finishes, under the
    linear point metrics' one key (frbenv.model.identity.linear_point_spec, fidelity ``"linear"``, shared
    with the environments and ``frb optimize``), and reads back points already there: an interrupted map
    resumes, and a map over points evaluated elsewhere computes nothing. ``threads``: the points of
    a row on that many threads in this process (frbenv.linear.batch; default ``NUMBA_NUM_THREADS``
    or the cores; worker processes use one each).
    """
    import time

    from frbenv.infra.parallel import run_tasks
    from frbenv.model.parameters import PARAMETERS
    x = np.asarray(inner if x is None else x, dtype=float)
    y = np.asarray(outer if y is None else y, dtype=float)
    for name, arr in ((x_name, x), (y_name, y)):
        if name not in PARAMETERS:
            raise ValueError(f"unknown map axis {name!r} (known: {', '.join(PARAMETERS)})")
        if arr.ndim != 1 or arr.size < 1 or not np.all(np.isfinite(arr)):
            raise ValueError(f"map axis {name!r} must be a non-empty 1-D array of finite values")
    if x_name == y_name:
        raise ValueError("the two map axes must differ")
    from frbenv.model.parameters import apply_parameters
    for name, arr in ((x_name, x), (y_name, y)):     # bad values fail here, not inside a worker
        for v in (arr.min(), arr.max()):
            apply_parameters(design, {name: float(v)})
    speed = design.max_speed_rpm if speed_rpm is None else real(speed_rpm, "speed_rpm", low=0.0, low_open=True)
    speed = float(speed)
    t0 = time.perf_counter()
    ys = y.copy()
    ys.setflags(write=False)           # one y axis shared by every row's task: no per-task copies
    if threads is not None:
        from frbenv.model.checks import integer
        threads = integer(threads, "threads", low=1)
    threads = 1 if (workers or dask) else threads    # in this process: the batch's threads
    tasks = [(design, x_name, y_name, float(xv), ys, speed, band_hz, model, threads) for xv in x]
    desc = f"log-dec map {len(x)}x{len(y)}"
    init = warm_up if (workers or dask) else None
    if store is None and not (workers or dask):     # in this process: the whole grid as one batch on threads
        try:
            rows = _map_in_process(design, x_name, y_name, x, ys, speed, band_hz, model, threads, progress, desc)
        except Exception as exc:       # row by row again, for run_tasks' TaskError naming the failing row
            run_tasks(_map_row, tasks, progress=False, desc=desc)
            raise exc
    elif store is None:
        rows = run_tasks(_map_row, tasks, workers=workers, dask=dask, progress=progress, desc=desc, initializer=init)
    else:
        import dataclasses as _dc

        from frbenv.infra.campaign import run_row_campaign
        from frbenv.linear.system import LinearModel
        from frbenv.model.identity import linear_point_spec
        settings = {"speed_rpm": speed, "band_hz": None if band_hz is None else list(band_hz),
                    "model": None if model is None else _dc.asdict(model)}
        point_model = LinearModel() if model is None else model

        def keys(task):    # one key per point: the linear point metrics' own, shared with envs and frb optimize
            return [linear_point_spec(design, {x_name: task[3], y_name: float(yv)}, speed, band_hz=band_hz,
                                      model=point_model) for yv in task[4]]
        from frbenv.infra.keys import design_hash as _settings_hash
        grid = {"settings": settings, x_name: [float(v) for v in x], y_name: [float(v) for v in y]}
        default = f"map-{design.hash[:12]}-{speed:g}rpm-{_settings_hash(grid)[:8]}"   # one campaign per design+grid
        stored = run_row_campaign(campaign or default, tasks, _map_row_records, store, keys_fn=keys,
                                  workers=workers, dask=dask, method="grid", settings=grid, progress=progress,
                                  desc=desc, initializer=init)       # the grid recorded: resumable exactly
        from frbenv.linear.points import PointMetrics
        rows = [[PointMetrics(**{**p, "least_stable": tuple(tuple(m) for m in p["least_stable"])}) for p in row]
                for row in stored]
    families = sorted({f for row in rows for p in row for f in p.family_min_logdec})
    fam = {f: np.array([[p.family_min_logdec.get(f, np.inf) for p in row] for row in rows]) for f in families}
    return LogDecMap(
        x_name=x_name, y_name=y_name, x=x, y=y, speed_rpm=speed,
        min_logdec=np.array([[p.min_logdec for p in row] for row in rows]), family_min_logdec=fam,
        limiting_family=np.array([[p.limiting_family for p in row] for row in rows], dtype=object),
        limiting_frequency_hz=np.array([[p.limiting_frequency_hz for p in row] for row in rows]),
        power_loss_w=np.array([[p.power_loss_w for p in row] for row in rows]),
        design_name=design.name, design_hash=design.hash, wall_s=time.perf_counter() - t0)
