"""frbenv: rotordynamic design of turbocharger rotors on floating ring bearings.

>>> import frbenv
>>> design = frbenv.load_design()                          # embedded baseline turbocharger
>>> from frbenv.linear import stability
>>> stability(design, speed_rpm=220_000).min_logdec        # doctest: +SKIP
"""
from importlib.metadata import PackageNotFoundError, version as _version

from frbenv.model.design import (Design, Disk, FloatingRingBearing, LinearBearing, Material, Oil, PlainJournalBearing,
                     ShaftElement, Unbalance, load_design)
from frbenv.model.errors import ConvergenceError, DesignError

try:
    __version__ = _version("frbenv")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.1.0"

__all__ = ["Design", "Disk", "FloatingRingBearing", "LinearBearing", "Material", "Oil", "PlainJournalBearing",
           "ShaftElement", "Unbalance", "load_design", "ConvergenceError", "DesignError", "__version__"]


def _register_envs() -> None:
    """Register ``frbenv/ClearanceDesign-v0`` and ``frbenv/ClearanceTuning-v0`` with Gymnasium
    (idempotent). Imports ``gymnasium.envs.registration`` (which loads the gymnasium package,
    about 0.1 s) but not the environment classes, which ``gym.make`` loads on first use; without
    Gymnasium installed this does nothing."""
    try:
        from frbenv.envs.registration import register_envs
        register_envs()
    except ModuleNotFoundError as exc:      # gymnasium is not installed: the physics works without it
        if not (exc.name or "").startswith("gymnasium"):
            raise


_register_envs()
