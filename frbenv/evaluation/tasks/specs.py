"""The benchmark tasks' definitions: plain data, one `TaskSpec` per versioned task id.

A task fixes everything that makes two results comparable: the rotor, the design space and its
bounds, the operating contexts (the training ones and the held-out ones), the metric and its
settings (the objective's own: `frbenv.evaluation.objective.Objective`,
`frbenv.evaluation.metrics.METRICS`), the fidelities with a deterministic nominal cost each,
and the reference (a table shipped in ``frbenv/data/tasks``). ``pinned`` holds the metric versions
the reference was built with (`frbenv.bifurcation.maps.STEADY_POINT_VERSION`,
`frbenv.infra.keys.LINEAR_POINT_VERSION`) and the digest of its store keys: when a metric or a
reference changes, the task gets a new version (``-v1``, ...) and its table is rebuilt
(benchmarks/build_task_tables.py); a task whose pinned versions are not the code's refuses to load.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Mapping

from frbenv.model.design import Design, load_design

__all__ = ["TABLE_KEYS", "CONTEXT_LEVELS", "CONTEXT_RANGES", "HELDOUT_CONTEXTS", "L9", "LINEAR_HELDOUT_CONTEXTS", "ROTORS", "TASKS", "TaskSpec", "l9_contexts", "rotor",
           "task_spec"]

#: the nine contexts of the contextual tasks: an L9 orthogonal array, three levels per factor (oil
#: inlet temperature, top speed, unbalance scale), each pair of factors a full 3 x 3 factorial
L9 = ((0, 0, 0), (0, 1, 1), (0, 2, 2), (1, 0, 1), (1, 1, 2), (1, 2, 0), (2, 0, 2), (2, 1, 0), (2, 2, 1))
#: the levels of the L9 factors (the environments' default context ranges: 90-120 degC, 0.8-1.0 x 220
#: krpm, 0.25-1.0 x the design's unbalance)
CONTEXT_LEVELS = {"inlet_temperature_c": (90.0, 105.0, 120.0), "speed_rpm": (176_000.0, 198_000.0, 220_000.0),
                  "unbalance_scale": (0.25, 0.625, 1.0)}
#: held-out contexts of the contextual tasks, off the L9 levels (the last one is the design's own
#: operating point, 105 degC, 220 krpm, the full unbalance), never among the training contexts
HELDOUT_CONTEXTS = ({"inlet_temperature_c": 97.5, "speed_rpm": 187_000.0, "unbalance_scale": 0.8125},
                    {"inlet_temperature_c": 112.5, "speed_rpm": 209_000.0, "unbalance_scale": 0.4375},
                    {"inlet_temperature_c": 105.0, "speed_rpm": 220_000.0, "unbalance_scale": 1.0})
#: the contextual tasks' observation ranges (the environments' default context ranges on the baseline):
#: an observation is the context mapped linearly from these onto [-1, 1]
CONTEXT_RANGES = {"inlet_temperature_c": (90.0, 120.0), "speed_rpm": (176_000.0, 220_000.0),
                  "unbalance_scale": (0.25, 1.0)}
#: held-out contexts of the linear contextual task: the linear screen ignores the unbalance, so the
#: design's own operating point (105 degC, 220 krpm) would repeat a training context there; this one
#: takes its place (off the levels too)
LINEAR_HELDOUT_CONTEXTS = HELDOUT_CONTEXTS[:2] + (
    {"inlet_temperature_c": 117.5, "speed_rpm": 181_500.0, "unbalance_scale": 1.0},)

#: nominal (deterministic) cost of one evaluation per metric, s: what a benchmark charges for it
#: beside the measured ``cost_s``: the linear screen about 3 ms; a steady point its table's median
#: measured cost, rounded to 0.1 s (each task's ``nominal_cost_s``)
LINEAR_NOMINAL_COST_S = 0.003


def l9_contexts() -> tuple[dict, ...]:
    """The nine L9 contexts (`L9`, `CONTEXT_LEVELS`), in the array's row order."""
    names = tuple(CONTEXT_LEVELS)
    return tuple({n: CONTEXT_LEVELS[n][row[k]] for k, n in enumerate(names)} for row in L9)


def _heavy_wheels(base: Design) -> Design:
    return dataclasses.replace(base, name=base.name + "-heavy-wheels", disks=tuple(
        dataclasses.replace(d, mass_kg=1.5 * d.mass_kg, diametral_inertia_kgm2=1.5 * d.diametral_inertia_kgm2,
                            polar_inertia_kgm2=1.5 * d.polar_inertia_kgm2) for d in base.disks))


def _sae30(base: Design) -> Design:
    return dataclasses.replace(base, name=base.name + "-SAE30-90C",
                               oil=dataclasses.replace(base.oil, grade="SAE30", inlet_temperature_c=90.0))


#: the rotors of the tasks (benchmarks/bench_premise.py's three): the embedded baseline, its wheels
#: 1.5 x heavier (mass and both inertias), and the baseline on SAE 30 oil at 90 degC inlet
ROTORS = ("baseline", "heavy_wheels", "sae30")


def rotor(name: str) -> Design:
    """The task rotor ``name`` (`ROTORS`) as a Design."""
    if name not in ROTORS:
        raise ValueError(f"rotor must be one of {ROTORS}, got {name!r}")
    base = load_design()
    return {"baseline": base, "heavy_wheels": _heavy_wheels(base), "sae30": _sae30(base)}[name]


@dataclass(frozen=True)
class TaskSpec:
    """One versioned task (module docstring), as plain data.

    Attributes
    ----------
    name, version, summary : str, int, str
        The id is ``frbenv/<name>-v<version>``.
    rotor : str
        The rotor's key (`rotor`).
    metric : str
        The target: ``"linear"`` or ``"steady"``.
    fidelities : tuple of str
        The ones the task's objective takes (``"tabular"``: the shipped reference table interpolated;
        ``"steady"``/``"linear"``: computed live).
    design_space : tuple of (str, float, float)
        (name, low, high) per design parameter.
    contexts, heldout : tuple of dict
        The training and the held-out contexts (a one-context task holds out its one context).
    table_grid : int
        The reference grid's points per axis.
    steady : mapping
        `frbenv.evaluation.steady.SteadySettings` fields.
    nominal_cost_s : mapping
        Seconds per evaluation of each live fidelity.
    pinned : mapping
        What the reference was built with (metric versions, table key).
    table : str or None
        The file stem of another task's table this one shares (same metric, rotor and contexts).
    """

    name: str
    version: int
    summary: str
    rotor: str
    metric: str
    fidelities: tuple
    design_space: tuple
    contexts: tuple
    heldout: tuple
    table_grid: int
    steady: Mapping = field(default_factory=dict)
    nominal_cost_s: Mapping = field(default_factory=dict)
    pinned: Mapping = field(default_factory=dict)
    table: str | None = None

    @property
    def id(self) -> str:
        """The registered id, Gymnasium's form ``frbenv/<Name>-v<N>``."""
        return f"frbenv/{self.name}-v{self.version}"

    @property
    def file_stem(self) -> str:
        """The reference table's file name without extension: ``<Name>-v<N>``, or the task's whose table
        it shares (``table``)."""
        return self.table or f"{self.name}-v{self.version}"

    @property
    def contextual(self) -> bool:
        """More than one training context."""
        return len(self.contexts) > 1

    def all_contexts(self) -> tuple[dict, ...]:
        """The training contexts, then the held-out ones not among them (the table's order)."""
        out = [dict(c) for c in self.contexts]
        out += [dict(c) for c in self.heldout if dict(c) not in out]
        return tuple(out)


def _nominal(design: Design) -> dict:
    return {"inlet_temperature_c": float(design.oil.inlet_temperature_c), "speed_rpm": float(design.max_speed_rpm),
            "unbalance_scale": 1.0}


_CLEARANCES = (("inner", 0.78, 1.65), ("outer", 0.84, 1.40))
_FILMS = (("inner_length", 0.8, 1.2), ("outer_length", 0.8, 1.2))


def _specs() -> dict[str, TaskSpec]:
    base_ctx = (_nominal(rotor("baseline")),)
    l9 = l9_contexts()
    steady_pin = {"steady_point_version": 4}
    linear_pin = {"linear_point_version": 2}
    one = dict(steady={}, table_grid=41, pinned=steady_pin)
    specs = [
        TaskSpec("Linear2D", 0, "linear screen, inner x outer clearance, the baseline at its own operating point "
                 "(smoke test: the optimum is the large-clearance corner)", "baseline", "linear", ("linear",),
                 _CLEARANCES, base_ctx, base_ctx, table_grid=21, pinned=linear_pin,
                 nominal_cost_s={"linear": LINEAR_NOMINAL_COST_S}),
        TaskSpec("Linear4DContextual", 0, "linear screen, both clearances and both film lengths, nine contexts",
                 "baseline", "linear", ("linear",), _CLEARANCES + _FILMS, l9, LINEAR_HELDOUT_CONTEXTS, table_grid=7,
                 pinned=linear_pin, nominal_cost_s={"linear": LINEAR_NOMINAL_COST_S}),
        TaskSpec("Steady2D", 0, "settled whirl at the compressor nose, inner x outer clearance, the baseline at "
                 "220 krpm", "baseline", "steady", ("tabular", "steady"), _CLEARANCES, base_ctx, base_ctx,
                 nominal_cost_s={"steady": 1.1}, **one),
        TaskSpec("SteadyContextual", 0, "settled response with unbalance at the compressor nose, inner x outer "
                 "clearance, nine contexts (oil inlet x top speed x unbalance)", "baseline", "steady",
                 ("tabular", "steady"), _CLEARANCES, l9, HELDOUT_CONTEXTS, table_grid=21,
                 steady={"unbalance_scale": None}, nominal_cost_s={"steady": 2.0}, pinned=steady_pin),
        TaskSpec("MultiFidelity2D", 0, "Steady2D's target with the linear screen as a cheap, misleading low "
                 "fidelity", "baseline", "steady", ("linear", "tabular", "steady"), _CLEARANCES, base_ctx, base_ctx,
                 steady={}, table_grid=41, pinned={**steady_pin, **linear_pin},
                 nominal_cost_s={"linear": LINEAR_NOMINAL_COST_S, "steady": 1.1}, table="Steady2D-v0"),
        TaskSpec("Steady2DHeavyWheels", 0, "Steady2D on the rotor with 1.5 x heavier wheels", "heavy_wheels",
                 "steady", ("tabular", "steady"), _CLEARANCES, base_ctx, base_ctx, nominal_cost_s={"steady": 1.3},
                 **one),
        TaskSpec("Steady2DSAE30", 0, "Steady2D on SAE 30 oil at 90 degC inlet", "sae30", "steady",
                 ("tabular", "steady"), _CLEARANCES, (_nominal(rotor("sae30")),), (_nominal(rotor("sae30")),),
                 nominal_cost_s={"steady": 1.2}, **one),
    ]
    return {s.id: s for s in specs}


#: the sha256 of each reference's store keys in order (benchmarks/build_task_tables.py prints it; a
#: rebuilt reference with another key is a new task version)
TABLE_KEYS = {
    "Linear2D-v0": "93d586049d2c56052a48bf3b1853adec7fab1c32576a91d58c1d8250533763cc",
    "Linear4DContextual-v0": "dc7c73f05893c41a589a159557224df3b80100d467773768002bc19f6edbddab",
    "Steady2D-v0": "e8441237442b4fe187f938c520f377750d65134178a15d831bd0e839d38f5299",
    "SteadyContextual-v0": "9463ce04543b92816d31290a9ad25d6b275950979d4c730cb099e4d2cb2aa04a",
    "Steady2DHeavyWheels-v0": "1fa2240a24f0712162506e3efc2cbf4302ea2203b2d615f5a920d12c62b56231",
    "Steady2DSAE30-v0": "d139bc1db913b6192b4b20d8b8f40aacd76190f07132ee74c4502090bd310cf8",
}


def _pin(spec: TaskSpec) -> TaskSpec:
    key = TABLE_KEYS.get(spec.file_stem)
    return dataclasses.replace(spec, pinned={**spec.pinned, "table_key": key}) if key else spec


#: every task, by id
TASKS: dict[str, TaskSpec] = {k: _pin(s) for k, s in _specs().items()}


def task_spec(task_id: str) -> TaskSpec:
    """The spec of ``task_id``.

    Parameters
    ----------
    task_id : str
        ``frbenv/<Name>-v<N>``; the ``frbenv/`` prefix may be left out.

    Returns
    -------
    TaskSpec

    Raises
    ------
    ValueError
        An unknown id (the message lists the tasks).
    """
    key = task_id if task_id.startswith("frbenv/") else f"frbenv/{task_id}"
    if key not in TASKS:
        raise ValueError(f"unknown task {task_id!r}; the tasks are {', '.join(TASKS)}")
    return TASKS[key]
