"""frbenv design problems as plain picklable callables for the search loops (`frb optimize`,
benchmarks/bench_search.py): the linear screen of named design parameters at one speed, and a short
nonlinear run-up of the same point.

Each evaluation returns a JSON-able metrics dict; `store_key` gives what identifies it in the
evaluation store (`frbenv.infra.store`), so identical points are computed once across campaigns.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["LinearProblem", "RunupProblem", "LOGDEC_CAP", "PROBLEM_VERSION", "linear_view"]

PROBLEM_VERSION = "surrogate.problems/2"   # layout of the stored run-up metrics (linear: frbenv.infra.keys)
LOGDEC_CAP = 10.0                          # larger (or +inf: no mode in the band) counts as this

_WARM = set()


def _warm(kind: str) -> None:
    """Compile (or load) the numba kernels once per process."""
    if kind in _WARM:
        return
    from frbenv.linear import warm_up
    warm_up()
    _WARM.add(kind)


@dataclass(frozen=True)
class LinearProblem:
    """Minimum log dec (and friction power) of ``design`` with the named parameters set, at
    ``speed_rpm`` (default: the design's top speed).

    Parameters
    ----------
    design : frbenv.model.design.Design
    names : tuple of str
        Design parameters (frbenv.model.parameters), e.g. ``("inner", "outer")``.
    bounds : tuple of (low, high)
        Search box of each parameter, its units.
    speed_rpm : float
    """

    design: object
    names: tuple
    bounds: tuple
    speed_rpm: float

    @classmethod
    def make(cls, design=None, names=("inner", "outer"), bounds=None, speed_rpm=None) -> LinearProblem:
        """With the parameters' default ranges (frbenv.model.parameters) and the top speed by default."""
        from frbenv.model.design import load_design
        from frbenv.model.parameters import PARAMETERS

        if design is None or isinstance(design, str):
            design = load_design(design)
        names = tuple(names)
        for n in names:
            if n not in PARAMETERS:
                raise ValueError(f"unknown design parameter {n!r} (known: {', '.join(PARAMETERS)})")
        if bounds is None:
            bounds = tuple(tuple(map(float, PARAMETERS[n].default_range)) for n in names)
        bounds = tuple((float(lo), float(hi)) for lo, hi in bounds)
        if len(bounds) != len(names):
            raise ValueError(f"bounds must have one (low, high) per parameter ({len(names)}), got {len(bounds)}")
        speed = float(design.max_speed_rpm if speed_rpm is None else speed_rpm)
        if not (math.isfinite(speed) and speed > 0):
            raise ValueError(f"speed_rpm must be > 0, got {speed_rpm!r}")
        return cls(design, names, bounds, speed)

    def values(self, x) -> dict:
        return {n: float(v) for n, v in zip(self.names, np.asarray(x, dtype=float).reshape(-1))}

    def store_key(self, x) -> tuple[dict, str, dict]:
        """``(design, fidelity, settings)`` of the evaluation at ``x`` for `frbenv.infra.store`: the
        linear point metrics' one key (`frbenv.model.identity.linear_point_spec`), shared with
        `frb map --store` and the environments' ``store=``."""
        from frbenv.linear.system import LinearModel
        from frbenv.model.identity import linear_point_spec

        return linear_point_spec(self.design, self.values(x), self.speed_rpm, model=LinearModel())

    def __call__(self, x) -> dict:
        """Metrics at ``x``: `linear_view` of `record`."""
        return linear_view(self.record(x))

    def record(self, x) -> dict:
        """The linear point metrics at ``x`` as stored (`frbenv.linear.PointMetrics` as plain data,
        ``min_logdec`` not capped), under `store_key`."""
        import dataclasses

        from threadpoolctl import threadpool_limits

        from frbenv.linear import evaluate_point

        _warm("linear")
        with threadpool_limits(limits=1, user_api="blas"):   # 60×60 systems: threads only thrash
            p = evaluate_point(self.design, self.values(x), self.speed_rpm)
        return dataclasses.asdict(p)


def linear_view(metrics: dict) -> dict:
    """What the search loops use of stored linear point metrics: ``min_logdec`` capped at
    LOGDEC_CAP (+inf: no mode in the band), ``power_loss_w`` (W), ``limiting_family``,
    ``limiting_frequency_hz`` (Hz)."""
    v = float(metrics["min_logdec"])
    if not (v < LOGDEC_CAP):
        v = LOGDEC_CAP
    return {"min_logdec": v, "power_loss_w": float(metrics["power_loss_w"]),
            "limiting_family": str(metrics.get("limiting_family", "")),
            "limiting_frequency_hz": float(metrics.get("limiting_frequency_hz", 0.0))}


@dataclass(frozen=True)
class RunupProblem:
    """A short nonlinear run-up (`frbenv.nonlinear.runup.simulate`) from ``(1 − band) × top`` to the top speed.

    Metric: ``amplitude_pp_m``, the orbit width (peak to peak, largest over 36 directions) at
    ``station`` over the last two thirds of the run-up, m: the largest of 10 equal speed bins
    without the first and the last (where the quasi-static detrend has its end effects); a film
    contact or a diverged integration gives ``contact: True`` and amplitude None.
    """

    design: object
    names: tuple
    top_rpm: float
    duration_s: float = 0.1
    band: float = 0.1
    unbalance_scale: float = 0.25
    station: str = "compressor_nose"

    def values(self, x) -> dict:
        return {n: float(v) for n, v in zip(self.names, np.asarray(x, dtype=float).reshape(-1))}

    def store_key(self, x) -> tuple[dict, str, dict]:
        return ({"design_hash": self.design.hash, **self.values(x)}, "nonlinear",
                {"source": PROBLEM_VERSION, "start_rpm": (1 - self.band) * self.top_rpm, "stop_rpm": self.top_rpm,
                 "duration_s": self.duration_s, "unbalance_scale": self.unbalance_scale, "station": self.station})

    def run(self, x):
        """The `frbenv.nonlinear.runup.RunUp` at ``x`` (raises frbenv.nonlinear.runup.SimulationError on divergence)."""
        from frbenv.model.parameters import apply_parameters
        from frbenv.nonlinear.runup import simulate

        point = apply_parameters(self.design, self.values(x))
        r = simulate(point, (1 - self.band) * self.top_rpm, self.top_rpm, self.duration_s,
                     unbalance_scale=self.unbalance_scale)
        failure = r.failure()            # simulate returns a numerical stop; this method raises it
        if failure is not None:
            raise failure
        return r

    def envelope(self, r, n_bins=1):
        """Orbit width vs speed over the last two thirds of run-up ``r`` (frbenv.signal.spectra.Envelope)."""
        from frbenv import spectra

        k = len(r.t_s) // 3
        z = r.displacement(self.station, "x")[k:] + 1j * r.displacement(self.station, "y")[k:]
        return spectra.displacement_envelope(r.t_s[k:], r.speed_rpm[k:], z, n_bins=n_bins, detrend=True)

    def amplitude_um(self, r) -> float:
        """The metric of run-up ``r``, µm peak to peak (see the class docstring)."""
        pp = np.asarray(self.envelope(r, n_bins=10).peak_to_peak_um, dtype=float)
        return float(np.max(pp[1:-1] if pp.size > 2 else pp))

    def __call__(self, x) -> dict:
        from frbenv import spectra
        from frbenv.nonlinear.runup import SimulationError

        try:
            r = self.run(x)
        except SimulationError as exc:
            return {"amplitude_pp_m": None, "contact": True, "error": str(exc)}
        if r.contact is not None:
            return {"amplitude_pp_m": None, "contact": True, "max_eccentricity": _json_ecc(r.max_eccentricity)}
        amp = self.amplitude_um(r) * spectra.UM_TO_M
        return {"amplitude_pp_m": amp, "contact": False, "max_eccentricity": _json_ecc(r.max_eccentricity)}


def _json_ecc(ecc) -> dict:
    """RunUp.max_eccentricity ({bearing: {film: ε}}) as plain floats."""
    return {str(b): {str(f): float(v) for f, v in films.items()} for b, films in dict(ecc).items()}
