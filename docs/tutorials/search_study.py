# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # A search study on the environment, with a cost budget
#
# A benchmark of two search methods on `frbenv/ClearanceDesign-v0`, the one-shot design
# environment, the way an RL or BO user would run one: each method may spend the same
# *evaluation cost* (the wall time the environment reports in `info["cost_s"]`), and is scored by
# its **regret**, the distance of its best design so far from the per-context optimum.
#
# The task: the four-parameter design space (both clearance multipliers and both film-length
# multipliers), the linear reward (min log dec at top speed) with a friction-power term, at one
# hot, fast operating context. Every number on this page comes from this page's own run.

# %%
import time
import warnings

import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np

import frbenv  # noqa: F401  (registers the environments)
import surrogate
from agents.search import ContextProblem, dense_optimum

ENV_KWARGS = dict(fidelity="linear", design_space=["inner", "outer", "inner_length", "outer_length"],
                  power_weight=1.0)
CONTEXT = {"inlet_temperature_c": 115.0, "speed_rpm": 200_000.0, "unbalance_scale": 1.0}
BUDGET_EVALUATIONS = 50       # the cost budget, in mean evaluation costs of this machine (below)
SEEDS = (0, 1, 2)

# the GP's length scales of parameters that barely matter reach their bound: said once here, not per fit
warnings.filterwarnings("ignore", message="GPSurrogate: dimension")

env = gym.make("frbenv/ClearanceDesign-v0", **ENV_KWARGS)
print(env.action_space, "->", env.unwrapped.objective.space.names)
print(env.observation_space, "(the context: oil inlet temperature, top speed, unbalance scale)")

# %% [markdown]
# One evaluation is one episode: `reset` with the study's context fixed, one `step` with the
# design as the action (in [−1, 1] per parameter), and the reward and its cost from the step:


# %%
def evaluate(action):
    env.reset(options={"context": CONTEXT})
    _, reward, terminated, _, info = env.step(np.asarray(action, dtype=np.float32))
    assert terminated                        # one step per episode
    return float(reward), float(info["cost_s"]), info


reward, cost, info = evaluate(np.zeros(4))
print(f"centre of the box: reward {reward:+.3f}, min log dec {info['metrics']['linear']['min_logdec']:+.3f}, "
      f"cost {cost * 1e3:.1f} ms")
print("parameters:", {k: round(v, 3) for k, v in info["parameters"].items()})

# %% [markdown]
# ## The reference: the per-context optimum
#
# Regret needs the optimum of this context. `agents.search.dense_optimum` evaluates the same
# objective as the environment on a full grid (7 points per axis here, 2401 designs) and polishes
# the best three with L-BFGS-B; its cost is charged to no method.

# %%
t0 = time.perf_counter()
reference = dense_optimum(ContextProblem.from_env_kwargs(CONTEXT, ENV_KWARGS), grid=7)
print(f"optimum {reference.value:+.4f} at", {k: round(v, 3) for k, v in zip(reference.names, reference.x)},
      f"({reference.n_evaluations} evaluations, {time.perf_counter() - t0:.1f} s)")

# %% [markdown]
# The budget is set in units of what one evaluation costs on this machine today (the median `cost_s`
# of ten random designs, evaluated through the environment and charged to no method), so that it buys
# about the same number of evaluations on a fast and on a slow or busy machine: here 50 such units.

# %%
probe = np.random.default_rng(99).uniform(-1.0, 1.0, (10, 4))
unit_s = float(np.median([evaluate(a)[1] for a in probe]))
COST_BUDGET_S = BUDGET_EVALUATIONS * unit_s
print(f"median evaluation cost {unit_s * 1e3:.1f} ms -> budget {COST_BUDGET_S:.3f} s of cost_s per search")

# %% [markdown]
# ## Two searches with the same budget
#
# *Random search* samples actions uniformly. *Bayesian optimisation* (`surrogate.BayesianOptimizer`,
# a Gaussian process with log expected improvement) proposes each action from the evaluations so
# far, through the same `ask()`/`tell()` interface as Optuna or scikit-optimize. Both stop when
# their summed `cost_s` reaches the budget. The BO's own model fitting is not in `cost_s`; it is
# reported apart, as wall time.


# %%
def run(method, seed):
    rng = np.random.default_rng(seed)
    opt = surrogate.BayesianOptimizer([(-1.0, 1.0)] * 4, budget=500, seed=seed) if method == "BO" else None
    spent, costs, best, t0 = 0.0, [], [], time.perf_counter()
    while spent < COST_BUDGET_S:
        a = opt.ask() if opt else rng.uniform(-1.0, 1.0, 4)
        r, c, _ = evaluate(a)
        if opt:
            opt.tell(a, r)
        spent += c
        costs.append(spent)
        best.append(max(r, best[-1]) if best else r)
    regret = np.maximum(reference.value - np.array(best), 0.0)
    return {"cost_s": np.array(costs), "regret": regret, "wall_s": time.perf_counter() - t0}


runs = {m: [run(m, s) for s in SEEDS] for m in ("random", "BO")}
for m, rs in runs.items():
    for s, r in zip(SEEDS, rs):
        print(f"{m:6s} seed {s}: {len(r['regret']):3d} evaluations in {r['cost_s'][-1]:.3f} s of cost_s "
              f"({r['wall_s']:.1f} s wall), final regret {r['regret'][-1]:.4f}")

# %% [markdown]
# ## The regret curve
#
# Regret of the best design so far against the evaluation cost spent, per seed (thin) and the
# median over seeds on a common cost axis (thick):

# %%
fig, ax = plt.subplots(figsize=(7.5, 4.5))
grid = np.linspace(max(r["cost_s"][0] for rs in runs.values() for r in rs), COST_BUDGET_S, 200)
for (m, rs), colour in zip(runs.items(), ("tab:grey", "tab:blue")):
    curves = []
    for r in rs:
        ax.step(r["cost_s"], r["regret"], where="post", color=colour, lw=0.7, alpha=0.6)
        idx = np.searchsorted(r["cost_s"], grid, side="right") - 1
        curves.append(np.where(idx >= 0, r["regret"][np.clip(idx, 0, None)], np.nan))
    ax.plot(grid, np.nanmedian(np.array(curves), axis=0), color=colour, lw=2.5, label=f"{m}, median of {len(rs)}")
ax.set_yscale("log")
ax.set_xlabel("evaluation cost spent, s (sum of info['cost_s'])")
ax.set_ylabel("regret (log dec)")
ax.set_title("ClearanceDesign-v0, 4 parameters, linear reward with power term")
ax.legend()
plt.show()

final = {m: np.median([r["regret"][-1] for r in rs]) for m, rs in runs.items()}
evals = {m: int(np.median([len(r["regret"]) for r in rs])) for m, rs in runs.items()}
print("median final regret:", {m: round(float(v), 4) for m, v in final.items()})
print("median evaluations within the budget:", evals)

# %% [markdown]
# ## Reading it
#
# * The cost axis is what the environment reports, so the same study at `fidelity="steady"` (the
#   settled whirl, 1-3 s a step instead of a few milliseconds) needs only another budget; the
#   evaluations a method gets for it then drop by a factor of several hundred, and a method's
#   overhead (here the GP fit, see the wall times above) stops mattering.
# * At the linear fidelity an evaluation costs milliseconds and the BO's model costs more than the
#   evaluations it saves in wall time; with the budget counted in evaluation cost, as for an
#   expensive simulation, the model pays.
# * A trained policy (`frb train`, [Agents and the RL benchmark](../agents.md)) answers a new
#   context in one evaluation, after a training bill of thousands: the same regret curve with the
#   training cost on the axis decides between it and a per-context search.
