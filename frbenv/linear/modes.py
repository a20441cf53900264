"""Linear modal and stability analysis: damped modes, log decrement, whirl, mode labels, Campbell.

The eigenproblem (λ²M + λ(C + ΩG) + K)u = 0 is solved in first-order form. Log decrement of a mode
λ = σ + iω (ω > 0): δ = −2πσ/ω, negative = unstable (docs/architecture.md (conventions)). Whirl is read from the orbit
sense of the eigenvector (forward = the sense of rotation, +x toward +y).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from frbenv.linear.eigen import _normalise, _single_blas_thread, damped_modes, logdec
from frbenv.linear.labels import (BENDING_RESIDUAL, RING_ENERGY_SHARE, UNDAMPED_LOGDEC, UndampedModeWarning,
                                  damping_logdec, energy_families, label_geometry, label_modes, mode_station,
                                  undamped_local, whirl_direction)
from frbenv.model.checks import integer, real
from frbenv.model.design import Design
from frbenv.rotor import DOF_PER_NODE
from frbenv.model.units import RAD_S_TO_HZ, RPM_TO_RAD_S

if TYPE_CHECKING:  # pragma: no cover
    pass

SHAPES = ("cylindrical", "conical", "bending", "ring")   # mode families (frbenv.linear.labels)
__all__ = ["BENDING_RESIDUAL", "RING_ENERGY_SHARE", "SHAPES", "UNDAMPED_LOGDEC", "Campbell", "Stability",
           "UndampedModeWarning", "campbell", "damped_modes", "label_geometry", "label_modes", "logdec",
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


def _check_speed(speed_rpm: float) -> float:
    return real(speed_rpm, "speed_rpm", low=0.0)


@_single_blas_thread
def modal(design: Design, speed_rpm: float, *, band_hz: tuple[float, float] | None = None,
          max_frequency_hz: float = math.inf, pressure_torque: bool = True) -> Stability:
    """Damped modes of the rotor on its bearings at ``speed_rpm``: `stability` on the full
    (unreduced) FE model (linear bearings, and floating rings on their linearised films).

    Parameters
    ----------
    design : Design
    speed_rpm : float
        Shaft speed (rpm), ≥ 0.
    band_hz : (float, float), optional
        Frequency band (Hz) of the modes that count for ``min_logdec``; all modes by default.
    max_frequency_hz : float
        Modes above this damped frequency (Hz) are left out.
    pressure_torque : bool
        As `frbenv.linear.system.LinearModel`'s.

    Returns
    -------
    Stability
        Modes sorted by damped frequency, with their families, whirl and log decrements.

    Raises
    ------
    InputError
        A negative or non-finite speed; InputTypeError for a non-bool ``pressure_torque``.
    """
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
    """Linear stability of the rotor–bearing system at ``speed_rpm``: the eigenvalues of
    (λ²M + λ(C + ΩG) + K) u = 0 and the log decrement δ = −2πσ/ω of each mode.

    Floating ring bearings enter as ring masses on their linearised films at the equilibrium of
    that speed (see `frbenv.linear.system` for the model and its switches).

    Parameters
    ----------
    design : Design
    speed_rpm : float
        Shaft speed (rpm), ≥ 0.
    band_hz : (float, float), optional
        Frequency band (Hz) of the modes that count for ``min_logdec``; all modes by default.
    max_frequency_hz : float
        Modes above this damped frequency (Hz) are left out.
    model : LinearModel, optional
        The linear model's switches (reduction, film model, pressure torque); the default model.
    frozen : optional
        The speed-independent assembly from `frbenv.linear.system.prepare`, reused across speeds.

    Returns
    -------
    Stability

    Raises
    ------
    InputError
        A negative or non-finite speed.
    ConvergenceError
        A floating ring's film equilibrium that does not converge.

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
    """Modes at each speed of ``speeds_rpm``: the lowest ``n_modes`` by damped frequency, with their
    energy family (``Stability.family``) as ``shape``.

    Parameters
    ----------
    design : Design
    speeds_rpm : array_like
        At least two shaft speeds (rpm).
    n_modes : int
        Modes kept per speed (≥ 1); missing ones are NaN.
    max_frequency_hz : float
        Modes above this damped frequency (Hz) are left out.
    progress : bool
        A progress bar on stderr.
    pressure_torque : bool
        As `modal`'s.

    Returns
    -------
    Campbell

    Raises
    ------
    ValueError
        Fewer than two speeds; InputError for a bad ``n_modes``.
    """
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


def warm_up() -> None:
    """Compile (or load from cache) the numba kernels of the linear screen once in this process:
    the film kernels and the compiled point (frbenv.linear.point_kernel).

    Returns
    -------
    None
    """
    from frbenv.linear.points import evaluate_point
    from frbenv.model.design import load_design
    d = load_design()
    stability(d, 0.5 * d.max_speed_rpm)
    evaluate_point(d, {}, 0.5 * d.max_speed_rpm)
