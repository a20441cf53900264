"""Process-level helpers of the objective: kernel warm-up, the BLAS thread limit, an LRU cache."""
from __future__ import annotations

import collections

import numpy as np

from frbenv.evaluation.spaces import canonical_fidelity
from frbenv.model.design import load_design

__all__ = ["warm_up"]

# --------------------------------------------------------------------------------------------
# process-level helpers: warm-up, BLAS threads
# --------------------------------------------------------------------------------------------
_WARM: set = set()


def warm_up(fidelity: str = "linear") -> None:
    """Compile or load (numba ``cache=True``) the kernels a fidelity needs, once per process.

    Parameters
    ----------
    fidelity : str
        A name of `FIDELITIES` (or a deprecated one).
    """
    fidelity = canonical_fidelity(fidelity)
    if "linear" not in _WARM:
        from frbenv.linear import warm_up as linear_warm_up
        linear_warm_up()
        _WARM.add("linear")
    if fidelity == "steady" and "steady" not in _WARM:
        from frbenv.nonlinear.flow import Flow
        d = load_design()
        flow = Flow(d, d.max_speed_rpm)
        flow.integrate(flow.y_eq, 1e-3)
        _WARM.add("steady")
    if fidelity == "runup" and "runup" not in _WARM:
        from frbenv.signal.waterfall import waterfall
        from frbenv.nonlinear.runup import simulate
        d = load_design()
        simulate(d, d.max_speed_rpm, d.max_speed_rpm, 2e-3)
        t = np.arange(512) / 1e4                  # the spectra's first call imports scipy.signal (~1-2 s)
        waterfall(t, np.full(512, 6e4), np.exp(2j * np.pi * 1e3 * t))
        _WARM.add("runup")


class _LRU:
    def __init__(self, size: int):
        self.size = size
        self.data: "collections.OrderedDict" = collections.OrderedDict()

    def get(self, key):
        hit = self.data.get(key)
        if hit is not None:
            self.data.move_to_end(key)
        return hit

    def put(self, key, value):
        if self.size <= 0:
            return
        self.data[key] = value
        if len(self.data) > self.size:
            self.data.popitem(last=False)

