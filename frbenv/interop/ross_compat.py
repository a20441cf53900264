"""What differs between the ROSS releases frbenv supports, in one place (docs/ross.md).

ROSS (``ross-rotordynamics`` on PyPI) is imported here and nowhere else in frbenv, and only when a
function of `frbenv.interop.ross` is called: importing frbenv never imports ROSS.

* ROSS 2.3 (the newest on Python 3.11-3.12) names the axis of a speed-dependent bearing table
  ``frequency``, ROSS 3.x (Python >= 3.13) ``speed``. Both evaluate such a table at the rotor speed in
  modal, Campbell and unbalance analyses.
* ROSS 3.x interpolates the table with a shape-preserving cubic (PCHIP) through the tabulated values.
  ROSS 2.3 fits a *smoothing* spline (``UnivariateSpline`` with its default smoothing) to four or
  more points, which does not pass through them: frbenv replaces those interpolants by the same
  PCHIP, so a film element gives frbenv's coefficients exactly at every tabulated speed in both.
* Both have 6 DOFs per shaft node ``[x, y, z, alpha, beta, theta]`` (frbenv's lateral
  ``[x, y, θx, θy]`` are ``[x, y, alpha, beta]``) and 3 ``[x, y, z]`` per point-mass node.
"""
from __future__ import annotations

import os
import sys
import warnings

import numpy as np

from frbenv.model.errors import FrbError

__all__ = ["RossMissingError", "import_ross", "ross_major", "speed_table_kwargs", "exact_interpolants",
           "lateral_dofs", "LATERAL"]

#: the lateral DOFs of a ROSS shaft node among its 6 ``[x, y, z, alpha, beta, theta]``, in frbenv's order
LATERAL = (0, 1, 3, 4)
_COEFFICIENTS = ("kxx", "kxy", "kyx", "kyy", "cxx", "cxy", "cyx", "cyy")
_SUPPORTED = "ross-rotordynamics 2.3 (Python 3.11-3.12) or 3.x >= 3.2 (Python >= 3.13)"


class RossMissingError(FrbError, ImportError):
    """ROSS is not installed (or is a release frbenv does not support); the message says what to install.

    Raised by `import_ross`, so by every function of `frbenv.interop.ross` that needs ROSS, when
    ``ross`` is missing, fails to import (ROSS 2.3 with plotly >= 7) or is neither 2.x nor 3.x.
    Also an ``ImportError``; it carries no attributes beyond the message.
    """


def import_ross():
    """The ``ross`` module, imported quietly, or `RossMissingError` naming the extra to install.

    ROSS's import prints a REFPROP banner from a C library on file descriptor 1: it is sent to
    stderr for the duration of the import, so that ``--json`` output stays clean.

    Returns
    -------
    module
        ``ross``.

    Raises
    ------
    RossMissingError
        ROSS is not installed (the ``[ross]`` extra).
    """
    if "ross" in sys.modules:
        rs = sys.modules["ross"]
    else:
        try:
            sys.stdout.flush()
            saved = os.dup(1)
        except (OSError, ValueError):          # no real stdout (captured): nothing to redirect
            saved = None
        try:
            if saved is not None:
                os.dup2(2, 1)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                import ross as rs
        except ImportError as exc:
            raise RossMissingError(f"frbenv.interop.ross needs ROSS, which is not installed ({exc}): "
                                   f"pip install 'frbenv[ross]' ({_SUPPORTED})") from None
        except Exception as exc:              # ROSS 2.3 fails at import with plotly >= 7
            raise RossMissingError(f"ROSS failed to import ({type(exc).__name__}: {str(exc)[:300]}); with "
                                   "ROSS 2.3 this is plotly >= 7: pip install 'frbenv[ross]' (pins plotly < 7 "
                                   "there)") from None
        finally:
            if saved is not None:
                sys.stdout.flush()
                os.dup2(saved, 1)
                os.close(saved)
    major = ross_major(rs)
    if major not in (2, 3):
        raise RossMissingError(f"ROSS {rs.__version__} is not supported; frbenv supports {_SUPPORTED}")
    return rs


def ross_major(rs) -> int:
    """The major version of the imported ROSS module ``rs`` (2 or 3 for the supported releases)."""
    try:
        return int(str(rs.__version__).split(".")[0])
    except (AttributeError, ValueError):
        return -1


def speed_table_kwargs(rs, speeds_rad_s) -> dict:
    """The keyword of ``BearingElement`` for a table over rotor speed (rad/s): ``frequency`` in
    ROSS 2.x, ``speed`` in ROSS 3.x (``None`` for a constant element)."""
    if speeds_rad_s is None:
        return {}
    return {"frequency" if ross_major(rs) == 2 else "speed": np.asarray(speeds_rad_s, dtype=float)}


class _Pchip:
    """PCHIP through the tabulated (speed, value) points, linear beyond the ends (as ROSS 3)."""

    def __init__(self, x, y):
        from scipy.interpolate import PchipInterpolator
        self.x = np.asarray(x, dtype=float)
        self.y = np.asarray(y, dtype=float)
        self.inner = PchipInterpolator(self.x, self.y, extrapolate=False) if self.x.size > 1 else None
        if self.inner is not None:
            d = self.inner.derivative()
            self.slopes = (float(d(self.x[0])), float(d(self.x[-1])))

    def __call__(self, x):
        x = np.asarray(x, dtype=float)
        if self.inner is None:
            return np.full(x.shape, self.y[0]) if x.shape else np.float64(self.y[0])
        out = np.where(x < self.x[0], self.y[0] + self.slopes[0] * (x - self.x[0]),
                       np.where(x > self.x[-1], self.y[-1] + self.slopes[1] * (x - self.x[-1]),
                                self.inner(np.clip(x, self.x[0], self.x[-1]))))
        return out if out.shape else np.float64(out)


def exact_interpolants(rs, element, speeds_rad_s, table: dict) -> None:
    """Make ``element`` (a ROSS ``BearingElement`` over ``speeds_rad_s``) return ``table``'s values
    exactly at the tabulated speeds: ROSS 2.x's smoothing splines are replaced by PCHIP; ROSS 3.x's
    own PCHIP already interpolates and is kept."""
    if ross_major(rs) != 2 or speeds_rad_s is None:
        return
    for name in _COEFFICIENTS:
        setattr(element, f"{name}_interpolated", _Pchip(speeds_rad_s, table[name]))


def lateral_dofs(rotor) -> np.ndarray:
    """Indices into a ROSS rotor's matrices of frbenv's DOFs, in frbenv's order: ``[x, y, alpha,
    beta]`` of each shaft node, then ``[x, y]`` of each point mass in the order of
    ``rotor.point_mass_elements`` (frbenv's floating rings, in bearing order, for a rotor of
    `frbenv.interop.ross.to_ross`)."""
    nd = int(rotor.number_dof)
    if nd != 6:
        raise RossMissingError(f"this ROSS rotor has {nd} DOFs per node; frbenv maps ROSS's 6-DOF rotors")
    idx = [nd * n + k for n in range(len(rotor.nodes)) for k in LATERAL]
    for p in rotor.point_mass_elements:
        g = p.dof_global_index
        idx += [int(g[f"x_{p.n}"]), int(g[f"y_{p.n}"])]
    return np.asarray(idx, dtype=int)
