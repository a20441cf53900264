"""MkDocs hook: one page per benchmark task id (``envs/tasks/<Name>-v<N>.md``), generated at build time
from the task's own spec, reference and environment (frbenv.evaluation.tasks), the way Gymnasium
documents an environment: spaces, episode, reward, fidelities with their costs, contexts with their
reference optima, pinned versions. The numbers come from the shipped tables, so a page cannot drift
from the task it documents. docs/tasks.md keeps the narrative of every task and the results."""
from __future__ import annotations

from mkdocs.structure.files import File

#: where the generated pages go (mkdocs.yml's nav lists them under Environments)
PAGE_DIR = "envs/tasks"



def _context_ranges() -> str:
    from frbenv.evaluation.tasks.specs import CONTEXT_RANGES
    unit = {"inlet_temperature_c": (1.0, "°C", "oil inlet"), "speed_rpm": (1e-3, "krpm", "top speed"),
            "unbalance_scale": (1.0, "", "unbalance scale")}
    parts = [f"{unit[n][2]} {lo * unit[n][0]:g}–{hi * unit[n][0]:g}{(' ' + unit[n][1]) if unit[n][1] else ''}"
             for n, (lo, hi) in CONTEXT_RANGES.items()]
    return ", ".join(parts) + ", each onto [−1, 1]"


def _reward(task) -> str:
    """The reward in words, with the task's own reference amplitude, penalty and cap."""
    if task.spec.metric == "steady":
        ref_um = task.table.amplitude_ref_m * 1e6
        return ("−A / (2 (c_i + c_o)): A the settled whirl's orbit size (peak to peak) at the compressor nose at "
                f"the top speed, a converged measurement, over the ring's nominal clearances ({ref_um:.0f} µm); an "
                f"infeasible design (film contact, numerical stop, unsettled whirl) {task._penalty():g}")
    from frbenv.evaluation.spaces import LOGDEC_CAP
    return f"the minimum logarithmic decrement at the top speed, capped at {LOGDEC_CAP:g}"


def task_page_uri(task_id: str) -> str:
    """The generated page of ``task_id`` ("frbenv/Steady2D-v0" → "envs/tasks/Steady2D-v0.md")."""
    return f"{PAGE_DIR}/{task_id.split('/')[-1]}.md"


def _anchor(task_id: str) -> str:
    return task_id.lower().replace("/", "")            # the toc extension's slug of "## frbenv/Name-vN"


def _fmt_ctx(c: dict) -> str:
    return f"{c['inlet_temperature_c']:g} °C, {c['speed_rpm'] / 1000:g} krpm, unbalance {c['unbalance_scale']:g}"


def _cost(task, fidelity: str) -> str:
    if fidelity == "tabular":
        return (f"tabular: the shipped table interpolated, microseconds a call; charged the nominal cost of the "
                f"steady evaluation it replays ({task.nominal_cost_s('tabular'):g} s)")
    measured = task.measured_cost_s(fidelity)
    m = "" if measured is None else f", measured median {measured:.3g} s"
    return f"{fidelity}: nominal {task.nominal_cost_s(fidelity):g} s{m}"


def task_page(task_id: str) -> str:
    """The Markdown of ``task_id``'s page."""
    import gymnasium as gym

    import frbenv.envs  # noqa: F401  (registers the ids)
    from frbenv.evaluation.tasks import Task
    task = Task(task_id)
    spec = task.spec
    env = gym.make(task_id)
    try:
        action, observation = env.action_space, env.observation_space
    finally:
        env.close()
    bounds = ", ".join(f"{n} {lo:g}–{hi:g}" for n, lo, hi in spec.design_space)
    obs = (f"the context ({_context_ranges()})" if spec.contextual
           else "all 0 (a one-context task)")
    lines = [
        f"# {task_id}", "",
        f"{spec.summary[0].upper()}{spec.summary[1:]}. What the task is for, how its reference was built and the "
        f"baselines' results: [Benchmark tasks](../../tasks.md#{_anchor(task_id)}). This page is generated from the "
        f"task itself at build time.", "",
        "| | |", "|---|---|",
        f"| Action Space | `{action}`: the design ({', '.join(task.names)}) on [−1, 1], mapped linearly onto the bounds |",
        f"| Observation Space | `{observation}`: {obs} |",
        "| Episode | one step, `terminated=True`, never truncated |",
        f"| Reward | larger is better: {_reward(task)} |",
        f"| Design space | {bounds} (multipliers of the design's nominal values) |",
        f"| Rotor | `{spec.rotor}` |",
        f"| Contexts | {len(task.contexts)} training / {len(task.heldout_contexts)} held out |",
        f"| Fidelities | {'; '.join(_cost(task, f) for f in spec.fidelities)} (default `{task.default_fidelity}`) |",
        f"| Pinned | {', '.join(f'{k} {v}' for k, v in sorted(spec.pinned.items()) if k != 'table_key')}"
        + (f"; table key `{spec.pinned['table_key'][:12]}…`" if "table_key" in spec.pinned else "") + " |",
        f"| import | `import frbenv.envs; gym.make(\"{task_id}\")`; `Task(\"{task_id}\")` |", "",
        "## Contexts and reference optima", "",
    ]
    steady = spec.metric == "steady"
    head = "| context | split | optimum | value ± uncertainty | random value |" + (" A (µm) | feasible |" if steady else "")
    lines += [head, "|" + "---|" * (head.count("|") - 1)]
    for split in ("train", "heldout"):
        for c in task.split(split):
            r = task.reference(c)
            x = ", ".join(f"{r['x'][n]:.3f}" for n in task.names)
            row = (f"| {_fmt_ctx(c)} | {'held out' if split == 'heldout' else 'train'} | ({x}) | "
                   f"{r['value']:.4f} ± {r['uncertainty']:.4f} | {r['random_value']:.4f} |")
            if steady:
                row += (f" {r['amplitude_um']:.2f} ± {r['amplitude_uncertainty_um']:.2f} | "
                        f"{100 * r['feasible_fraction']:.1f} % |")
            lines.append(row)
    lines += ["", "## Use", "", "```python", "import gymnasium as gym", "import frbenv.envs                 # registers the ids",
              "from frbenv.evaluation.tasks import Task", "",
              f"env = gym.make(\"{task_id}\")", "obs, info = env.reset(seed=0)",
              "obs, reward, terminated, truncated, info = env.step(env.action_space.sample())", "",
              f"task = Task(\"{task_id}\")", "ctx = task.reset(seed=0)",
              f"task.objective({[round((lo + hi) / 2, 3) for _, lo, hi in spec.design_space]}, context=ctx)"
              "   # value, uncertainty, feasible, cost_s, nominal_cost_s",
              "```", "", "## Version history", "",
              f"* v{spec.version}: initial release.", ""]
    return "\n".join(lines)


def on_files(files, config):
    """Add the generated page of every registered task."""
    from frbenv.evaluation.tasks import TASKS
    for tid in TASKS:
        files.append(File.generated(config, task_page_uri(tid), content=task_page(tid)))
    return files
