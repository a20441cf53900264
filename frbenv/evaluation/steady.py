"""The ``steady`` fidelity of the objective: the settled whirl of the nonlinear model, not a run-up.

One definition, `frbenv.bifurcation.maps.steady_point` (the settled state swept up the
``fractions`` of the top speed, unbalance-free by default; its first Hopf speed, largest film
eccentricity and contact speed), stored under its one key
(`frbenv.model.identity.steady_point_spec`), so nonlinear maps (``frb map --fidelity
steady --store``), ``frb optimize --fidelity steady`` and the environments read each other's
points. The value (`steady_amplitude` is its one definition, `steady_value` what an optimiser
or an environment is told)::

    value = −A / amplitude_ref_m

with A the orbit size (frbenv.signal.orbit) at the station at the top speed (``over="top"``) or the
largest over the sweep speeds (``over="range"``: the largest of the run-down's measured speeds, each
converged or shown to stay below it, frbenv.bifurcation.rundown), a measurement with its uncertainty
(frbenv.bifurcation.settled, ``settled`` its settings);
amplitude_ref_m as the nonlinear fidelity's (default 2 (c_i + c_o) of the first FRB at nominal
clearances). A film contact anywhere on the sweep, a numerical stop of the sweep, or a whirl that has
not settled is infeasible: ``value`` None, the reward ``contact_penalty`` and ``terminated``.
Cost: the Hopf scan on the compiled linear screen, then one settled measurement per sweep speed
(docs/rl.md: shorter sweeps); measured figures in benchmarks/RESULTS.md, section "Costs and accuracies that docstrings quoted".
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Mapping

from frbenv.bifurcation.maps import steady_amplitude
from frbenv.bifurcation.settled import SettledSettings
from frbenv.evaluation.spaces import _finite, settings_from_any

__all__ = ["SteadySettings", "steady_amplitude", "steady_value"]


@dataclass(frozen=True)
class SteadySettings:
    """What the ``steady`` fidelity computes (module docstring).

    Parameters
    ----------
    fractions : tuple of float
        Sweep speeds, fractions of the top speed (rising, ending at 1).
    station : str
        Where the orbit size A is measured.
    unbalance_scale : float or None
        None: the context's (the settled response with unbalance); a number: that scale
        (default 0: the whirl limit cycle of the unbalance-free rotor).
    over : {"top", "range"}
        A at the top speed, or the largest over the sweep.
    criticality : bool
        Also find whether the first Hopf point is sub- or supercritical (`frbenv.bifurcation.maps.steady_point`).
    contact_penalty : float
        Raw reward of an infeasible point.
    settled : SettledSettings
        When a measurement counts as settled (`frbenv.bifurcation.settled`).
    """

    fractions: tuple = (0.25, 0.4, 0.55, 0.7, 0.85, 1.0)
    station: str = "compressor_nose"
    unbalance_scale: float | None = 0.0
    over: str = "top"                 # "top": p-p at the top speed; "range": the largest over the sweep
    criticality: bool = False
    contact_penalty: float = -10.0
    settled: SettledSettings = SettledSettings()

    def __post_init__(self):
        if isinstance(self.settled, Mapping):
            object.__setattr__(self, "settled", SettledSettings(**self.settled))
        if not isinstance(self.settled, SettledSettings):
            raise TypeError(f"steady settled must be a SettledSettings or a dict of its fields, got {self.settled!r}")
        fr = tuple(_finite("steady fractions", f) for f in self.fractions)
        if not fr or fr[-1] != 1.0 or any(not 0 < f <= 1 for f in fr) or any(b <= a for a, b in zip(fr, fr[1:])):
            raise ValueError(f"steady fractions must rise strictly in (0, 1] and end at 1.0, got {self.fractions!r}")
        object.__setattr__(self, "fractions", fr)
        if self.unbalance_scale is not None and not _finite("steady unbalance_scale", self.unbalance_scale) >= 0:
            raise ValueError(f"steady unbalance_scale must be None or >= 0, got {self.unbalance_scale!r}")
        if self.over not in ("top", "range"):
            raise ValueError(f"steady over must be 'top' or 'range', got {self.over!r}")
        if not isinstance(self.station, str):
            raise TypeError(f"steady station must be a station name, got {self.station!r}")
        if type(self.criticality).__name__ not in ("bool", "bool_"):
            raise TypeError(f"steady criticality must be a bool, got {self.criticality!r}")
        _finite("steady contact_penalty", self.contact_penalty)

    @classmethod
    def from_any(cls, spec) -> "SteadySettings":
        return settings_from_any(cls, spec, "steady")

    def as_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["fractions"] = list(self.fractions)
        d["settled"] = self.settled.as_dict()
        return d

    @property
    def report(self) -> str:
        """What the steady point measures to convergence: the top speed (``over="top"``) or, beyond it,
        the largest whirl on the run-down through the sweep speeds (``"range"``)."""
        return "last" if self.over == "top" else "range"

    def scale(self, context: Mapping[str, float]) -> float:
        """The unbalance scale of the sweep at ``context``."""
        return float(context["unbalance_scale"]) if self.unbalance_scale is None else float(self.unbalance_scale)


def steady_value(metrics: Mapping, settings: SteadySettings, amplitude_ref_m: float) -> float | None:
    """The ``steady`` value of stored steady point metrics, −A / amplitude_ref_m.

    Parameters
    ----------
    metrics : mapping
        A steady point's metrics (`frbenv.bifurcation.maps.steady_point`).
    settings : SteadySettings
        Its ``over`` picks A (`steady_amplitude`): at the top speed or the largest over the sweep.
    amplitude_ref_m : float
        The orbit size that scores −1, m.

    Returns
    -------
    float or None
        None when infeasible (a contact, a numerical stop, an unsettled whirl).
    """
    got = steady_amplitude(metrics, settings.over)
    return None if got is None else -got[0] * 1e-6 / amplitude_ref_m
