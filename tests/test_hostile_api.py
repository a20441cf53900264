"""Hostile inputs to the Python API and the environments: each raises an error of the expected
built-in type (``ValueError``/``TypeError``, and for frbenv's own checks an
:class:`~frbenv.model.errors.FrbError`) whose message names the argument — never a NaN result, a
silent fix, or an error from deep inside NumPy/numba (issue "reliability and safety")."""
from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import frbenv
from frbenv.model.errors import FrbError

NAN, INF = float("nan"), float("inf")


def design():
    return frbenv.load_design()


def _stability(speed):
    from frbenv.linear import stability
    return lambda: stability(design(), speed)


def _campbell(speeds, **kw):
    from frbenv.linear import campbell
    return lambda: campbell(design(), speeds, **kw)


def _map(**kw):
    from frbenv.linear import logdec_map
    args = {"inner": [1.0, 1.1], "outer": [1.0, 1.1], "speed_rpm": 100_000.0}
    args.update(kw)
    return lambda: logdec_map(design(), **args)


def _clear(**kw):
    return lambda: design().with_clearances(**kw)


def _ring(speed=100_000.0, load=(0.0, -4.0), **kw):
    from frbenv.films.ring import ring_equilibrium
    d = design()
    return lambda: ring_equilibrium(d.bearings[0], d.oil, speed, load, **kw)


def _viscosity(temperature):
    from frbenv.model.oil import viscosity_model
    return lambda: viscosity_model(design().oil).viscosity_pa_s(temperature)


def _apply(values):
    from frbenv.model.parameters import apply_parameters
    return lambda: apply_parameters(design(), values)


def _solve_film(**kw):
    from frbenv.films.fdm import solve_film
    args = dict(x=1e-6, y=-5e-6, vx=0.0, vy=0.0, omega_journal=1e4, omega_bearing=2e3, mu=5e-3, radius=4.5e-3,
                length=5e-3, clearance=1.5e-5)
    args.update(kw)
    return lambda: solve_film(**args)


# (id, call, expected exception, words in the message)
API = [
    ("stability-speed-nan", _stability(NAN), ValueError, "speed_rpm"),
    ("stability-speed-inf", _stability(INF), ValueError, "speed_rpm"),
    ("stability-speed-negative", _stability(-1.0), ValueError, "speed_rpm"),
    ("stability-speed-zero-frb", _stability(0.0), ValueError, "speed_rpm"),
    ("stability-speed-bool", _stability(True), TypeError, "speed_rpm"),
    ("stability-speed-string", _stability("220000"), TypeError, "speed_rpm"),
    ("stability-speed-none", _stability(None), TypeError, "speed_rpm"),
    ("stability-speed-complex", _stability(1e5 + 1j), TypeError, "speed_rpm"),
    ("stability-speed-array", _stability(np.array([1e5, 2e5])), TypeError, "speed_rpm"),
    ("campbell-speeds-nan", _campbell([1e4, NAN]), ValueError, "speed"),
    ("campbell-speeds-negative", _campbell([-1e4, 1e4]), ValueError, "speed"),
    ("campbell-speeds-empty", _campbell([]), ValueError, "speed"),
    ("campbell-modes-zero", _campbell([1e4, 2e4], n_modes=0), ValueError, "n_modes"),
    ("map-speed-zero", _map(speed_rpm=0.0), ValueError, "speed_rpm"),
    ("map-speed-nan", _map(speed_rpm=NAN), ValueError, "speed_rpm"),
    ("map-speed-bool", _map(speed_rpm=True), TypeError, "speed_rpm"),
    ("map-axis-nan", _map(inner=[1.0, NAN]), ValueError, "inner"),
    ("map-axis-empty", _map(inner=[]), ValueError, "inner"),
    ("map-axis-2d", _map(inner=[[1.0, 1.1]]), ValueError, "inner"),
    ("map-axis-unknown", _map(x_name="nope"), ValueError, "nope"),
    ("map-axes-equal", _map(x_name="outer", y_name="outer"), ValueError, "axes"),
    ("map-axis-multiplier-zero", _map(inner=[0.0, 1.0]), ValueError, "inner"),
    ("clearances-inner-huge", _clear(inner=1000), ValueError, "not a film clearance"),
    ("clearances-outer-huge", _clear(outer=50.0), ValueError, "not a film clearance"),
    ("clearances-zero", _clear(inner=0.0), ValueError, "inner"),
    ("clearances-negative", _clear(outer=-1.0), ValueError, "outer"),
    ("clearances-nan", _clear(inner=NAN), ValueError, "inner"),
    ("clearances-bool", _clear(inner=True), TypeError, "inner"),
    ("clearances-string", _clear(outer="1.1"), TypeError, "outer"),
    ("clearances-bearing-unknown", lambda: design().with_clearances(1.1, bearing="nope"), ValueError, "nope"),
    ("replace-bearing-unknown", lambda: design().replace_bearing("nope", node=3), ValueError, "nope"),
    ("load-design-missing", lambda: frbenv.load_design("/nonexistent/x.toml"), FileNotFoundError, "x.toml"),
    ("load-design-number", lambda: frbenv.load_design(3.5), TypeError, "3.5"),
    ("ring-speed-zero", _ring(speed=0.0), ValueError, "speed"),
    ("ring-speed-nan", _ring(speed=NAN), ValueError, "speed"),
    ("ring-speed-bool", _ring(speed=True), TypeError, "speed"),
    ("ring-load-nan", _ring(load=(NAN, -4.0)), ValueError, "load"),
    ("ring-load-shape", _ring(load=(1.0, 2.0, 3.0)), ValueError, "load"),
    ("ring-film-model-unknown", _ring(film_model="magic"), ValueError, "magic"),
    ("ring-ratio-negative", _ring(ring_speed_ratio=-0.2), ValueError, "ring_speed_ratio"),
    ("ring-ratio-above-one", _ring(ring_speed_ratio=1.5), ValueError, "ring_speed_ratio"),
    ("viscosity-temperature-nan", _viscosity(NAN), ValueError, "temperature"),
    ("viscosity-temperature-string", _viscosity("hot"), TypeError, "temperature"),
    ("viscosity-temperature-absolute-zero", _viscosity(-300.0), ValueError, "temperature"),
    ("parameters-unknown", _apply({"nope": 1.0}), ValueError, "nope"),
    ("parameters-nan", _apply({"inner": NAN}), ValueError, "inner"),
    ("parameters-bool", _apply({"inner": True}), TypeError, "inner"),
    ("fdm-clearance-zero", _solve_film(clearance=0.0), ValueError, "clearance"),
    ("fdm-mu-negative", _solve_film(mu=-1e-3), ValueError, "mu"),
    ("fdm-x-nan", _solve_film(x=NAN), ValueError, "x"),
    ("fdm-x-string", _solve_film(x="0"), TypeError, "x"),
    ("fdm-cavitation-unknown", _solve_film(cavitation="magic"), ValueError, "magic"),
]


@pytest.mark.parametrize("case, call, kind, words", API, ids=[c[0] for c in API])
def test_api_refuses_hostile_input(case, call, kind, words):
    with pytest.raises(kind) as info:
        call()
    msg = str(info.value)
    for w in ([words] if isinstance(words, str) else words):
        assert w.lower() in msg.lower(), f"{case}: {msg!r} does not name {w!r}"


# ----------------------------------------------------------------------------- environments
def _make(env_id="frbenv/ClearanceDesign-v0", **kw):
    return lambda: gym.make(env_id, fidelity="linear", **kw)


ENV_MAKE = [
    ("fidelity-unknown", lambda: gym.make("frbenv/ClearanceDesign-v0", fidelity="magic"), ValueError, "fidelity"),
    ("design-missing-file", _make(design="/nonexistent/r.toml"), FileNotFoundError, "r.toml"),
    ("design-space-unknown", _make(design_space=("inner", "nope")), ValueError, "nope"),
    ("design-space-empty", _make(design_space=()), ValueError, "design_space"),
    ("speeds-negative", _make(speeds=(-0.5,)), ValueError, "speeds"),
    ("speeds-nan", _make(speeds=(NAN,)), ValueError, "speeds"),
    ("speeds-empty", _make(speeds=()), ValueError, "speeds"),
    ("family-unknown", _make(family="wobble"), ValueError, "family"),
    ("band-reversed", _make(band_hz=(100.0, 1.0)), ValueError, "band_hz"),
    ("power-weight-nan", _make(power_weight=NAN), ValueError, "power_weight"),
    ("power-budget-negative", _make(power_budget=-5.0), ValueError, "power_budget"),
    ("power-budget-penalty-negative", _make(power_budget=100.0, power_budget_penalty=-10.0), ValueError,
     "power_budget_penalty"),
    ("power-budget-penalty-nan", _make(power_budget=100.0, power_budget_penalty=NAN), ValueError,
     "power_budget_penalty"),
    ("tolerance-negative", _make(tolerance={"inner": -0.1}), ValueError, "tolerance"),
    ("tolerance-unknown", _make(tolerance={"nope": 0.1}), ValueError, "nope"),
    ("reward-scale-nan", _make(reward_scale=NAN), ValueError, "reward_scale"),
    ("reward-scale-zero", _make(reward_scale=0.0), ValueError, "reward_scale"),
    ("cache-size-negative", _make(cache_size=-1), ValueError, "cache_size"),
    ("render-mode-unknown", _make(render_mode="vr"), ValueError, "render_mode"),
    ("render-grid-one", _make(render_map_grid=1), ValueError, "render_map_grid"),
    ("context-unknown", _make(context={"humidity": (0.1, 0.2)}), ValueError, "humidity"),
    ("context-reversed", _make(context={"speed_rpm": (2e5, 1e5)}), ValueError, "speed_rpm"),
    ("surrogate-not-a-model", lambda: gym.make("frbenv/ClearanceDesign-v0", fidelity="surrogate", surrogate=3),
     (TypeError, ValueError), "surrogate"),
    ("tuning-start-unknown", _make("frbenv/ClearanceTuning-v0", start="somewhere"), ValueError, "start"),
]


@pytest.mark.parametrize("case, make, kind, words", ENV_MAKE, ids=[c[0] for c in ENV_MAKE])
def test_env_construction_refuses_hostile_settings(case, make, kind, words):
    with pytest.raises(kind) as info:
        make()
    assert words.lower() in str(info.value).lower(), str(info.value)


ACTIONS = [
    ("nan", np.array([NAN, 0.0]), ValueError, "finite"),
    ("inf", np.array([INF, 0.0]), ValueError, "finite"),
    ("too-short", np.array([0.1]), ValueError, "shape"),
    ("too-long", np.array([0.1, 0.2, 0.3]), ValueError, "shape"),
    ("matrix", np.zeros((2, 2)), ValueError, "shape"),
    ("string", "left", TypeError, "action"),
    ("none", None, TypeError, "action"),
    ("complex", np.array([0.1 + 1j, 0.2]), TypeError, "complex"),
    ("dict", {"inner": 0.1}, TypeError, "action"),
    ("ragged", [[0.1], [0.2, 0.3]], (TypeError, ValueError), "action"),
]


@pytest.mark.parametrize("env_id", ["frbenv/ClearanceDesign-v0", "frbenv/ClearanceTuning-v0"])
@pytest.mark.parametrize("case, action, kind, words", ACTIONS, ids=[c[0] for c in ACTIONS])
def test_env_step_refuses_hostile_actions(env_id, case, action, kind, words):
    env = gym.make(env_id, fidelity="linear")
    env.reset(seed=0)
    with pytest.raises(kind) as info:
        env.step(action)
    assert words.lower() in str(info.value).lower(), str(info.value)
    # the environment is still usable after the refusal
    _, reward, *_ = env.step(np.zeros(2, dtype=np.float32))
    assert math.isfinite(reward)


RESETS = [
    ("options-unknown-key", {"contxt": {}}, ValueError, "unknown"),
    ("options-not-a-mapping", ["context"], TypeError, "options"),
    ("context-not-a-mapping", {"context": 3}, TypeError, "context"),
    ("context-unknown-variable", {"context": {"humidity": 0.5}}, ValueError, "humidity"),
    ("context-nan", {"context": {"speed_rpm": NAN}}, ValueError, "speed_rpm"),
    ("context-outside", {"context": {"speed_rpm": 1e9}}, ValueError, "speed_rpm"),
    ("context-bool", {"context": {"speed_rpm": True}}, ValueError, "speed_rpm"),
]


@pytest.mark.parametrize("case, options, kind, words", RESETS, ids=[c[0] for c in RESETS])
def test_env_reset_refuses_hostile_options(case, options, kind, words):
    env = gym.make("frbenv/ClearanceDesign-v0", fidelity="linear")
    with pytest.raises(kind) as info:
        env.reset(seed=0, options=options)
    assert words.lower() in str(info.value).lower(), str(info.value)


def test_frbenv_checks_raise_frb_errors():
    """frbenv's own checks raise FrbError subclasses, which the CLI reports without a traceback."""
    for call in (_stability(NAN), _clear(inner=1000), _ring(speed=NAN), _map(speed_rpm=0.0)):
        with pytest.raises(FrbError):
            call()


def test_the_catalogue_holds_at_least_90_cases():
    assert len(API) + len(ENV_MAKE) + 2 * len(ACTIONS) + len(RESETS) >= 90
