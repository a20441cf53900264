"""The film models by name, for ``film_model="short"`` | ``"fdm"`` arguments.

A `FilmModel` carries a model's ring equilibrium and single-film equilibrium (the call
shapes of `frbenv.films.ring.ring_equilibrium` and `frbenv.films.ring.film_equilibrium`
without ``film_model``), whether it takes solver options (grid, cavitation, feed, ...), and the
model whose equilibrium starts its iterations (``estimate``). The dispatchers in
`frbenv.films.ring` are the only code that combines two models; the models themselves
(`frbenv.films.short_ring`, `frbenv.films.fdm_ring`) know nothing of each other.

Models load on first use: importing the registry imports neither.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from frbenv.model.errors import InputError

__all__ = ["FilmModel", "film_model", "names", "register"]


@dataclass(frozen=True)
class FilmModel:
    """One film model: ``ring_equilibrium(bearing, oil, speed_rpm, load_n, *, ring_speed_ratio,
    pressure_torque, viscosities_pa_s, gravity_m_s2, **options)`` and ``film_equilibrium(load_n,
    omega_journal, omega_bearing, mu, radius, length, clearance, *, pressure_torque, **options)``.

    ``takes_options``: the functions take model options (else none may be given). ``estimate``:
    name of the model whose equilibrium the dispatchers pass as the ``estimate`` option (the
    starting point of this model's iterations), or None.
    """

    name: str
    ring_equilibrium: Callable
    film_equilibrium: Callable
    takes_options: bool = False
    estimate: str | None = None


def _short() -> FilmModel:
    from frbenv.films import short_ring
    return FilmModel("short", short_ring.ring_equilibrium_short, short_ring.film_equilibrium_short)


def _fdm() -> FilmModel:
    from frbenv.films import fdm_ring
    return FilmModel("fdm", fdm_ring.ring_equilibrium_fdm, fdm_ring.film_equilibrium_fdm,
                     takes_options=True, estimate="short")


_LOADERS: dict[str, Callable[[], FilmModel]] = {"short": _short, "fdm": _fdm}
_MODELS: dict[str, FilmModel] = {}


def names() -> tuple[str, ...]:
    """Names of the registered film models ("short", "fdm", then any registered later)."""
    return tuple(_LOADERS)


def register(name: str, loader: Callable[[], FilmModel]) -> None:
    """Add a film model: ``loader()`` returns its `FilmModel` (called on first use)."""
    if not isinstance(name, str) or not name:
        raise InputError(f"film model name must be a non-empty string, got {name!r}")
    if name in _LOADERS:
        raise InputError(f"film model {name!r} is already registered")
    _LOADERS[name] = loader


def film_model(name: str) -> FilmModel:
    """The film model called ``name``; InputError naming the known models otherwise."""
    model = _MODELS.get(name) if isinstance(name, str) else None
    if model is None:
        loader = _LOADERS.get(name) if isinstance(name, str) else None
        if loader is None:
            known = [repr(n) for n in _LOADERS]
            raise InputError(f"film_model must be {', '.join(known[:-1])} or {known[-1]}, got {name!r}")
        model = _MODELS[name] = loader()
    return model
