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
# # Reading a bifurcation diagram and a nonlinear map
#
# The linear screen says at which speed the equilibrium of the rotor on its oil films loses
# stability. It does not say what the rotor does after that: how large the whirl grows, whether it
# jumps, whether it stays when the speed comes down again. This page computes, for the baseline
# turbocharger, the three pictures that answer that, and reads them as a rotordynamics engineer
# would:
#
# 1. the **Hopf points**: where the equilibrium loses stability, and whether the whirl is born
#    small (supercritical) or jumps in (subcritical);
# 2. the **bifurcation diagram**: the whirl orbit traced up in speed with its Floquet stability,
#    and the settled state swept up and down the speed range (hysteresis);
# 3. the **nonlinear map**: the settled whirl at top speed over the clearance plane, beside the
#    linear screen's ranking of the same designs.
#
# The speed range and the grids are kept small so that the page runs in about a minute; the full
# versions are `frb bifurcation` and `frb map --fidelity steady` ([Nonlinear landscape](../nonlinear.md)).
# Every number below is this page's own output.

# %%
import time
import warnings

import matplotlib.pyplot as plt
import numpy as np

import frbenv
from frbenv.bifurcation import hopf_points
from frbenv.bifurcation.continuation import bifurcation
from frbenv.bifurcation.maps import nonlinear_map
from frbenv.plots import bifurcation as bifurcation_plots

# tqdm's notebook progress bars need ipywidgets; the batch runners' bars are off here anyway
warnings.filterwarnings("ignore", message="IProgress not found")

design = frbenv.load_design()          # the embedded baseline; load_design("my.toml") for yours
TOP = design.max_speed_rpm
print(design.name, f"top speed {TOP:.0f} rpm")

# %% [markdown]
# ## 1. Hopf points
#
# Each destabilising Hopf point is a speed where a mode's log decrement crosses zero. Its
# criticality comes from the first Lyapunov coefficient of the nonlinear film forces: negative
# (supercritical) means the whirl grows continuously from zero amplitude as the speed rises past it.

# %%
t0 = time.perf_counter()
hopf = hopf_points(design, 20_000, TOP, step_rpm=10_000)
for h in hopf:
    print(f"{h.speed_rpm / 1e3:6.1f} krpm  {h.family:12s} {h.frequency_hz:7.1f} Hz  {h.direction:14s} "
          f"{h.criticality:14s} (Lyapunov coefficient {h.lyapunov:+.2e})")
print(f"({time.perf_counter() - t0:.1f} s)")

# %% [markdown]
# ## 2. The bifurcation diagram
#
# From the first Hopf point, the whirl orbit is followed in speed by pseudo-arclength continuation
# (Newton multiple shooting on the run-up model at constant speed, with the speed an unknown, so the
# branch can turn at a fold and come back), and each orbit's Floquet multipliers say whether it is
# stable. Beside the traced branch, the settled state is swept up and then down the speed range:
# where the two sweeps settle in different states, the rotor has hysteresis. Here from 40 to
# 100 krpm, the sweeps in steps of 20 krpm:

# %%
t0 = time.perf_counter()
b = bifurcation(design, 40_000, 100_000, step_rpm=10_000, sweep_step_rpm=20_000)
print(f"diagram in {time.perf_counter() - t0:.0f} s")
for br in b.branches:
    stable = [c.speed_rpm for c in br.cycles if c.exists and c.stable]
    unstable = [c.speed_rpm for c in br.cycles if c.exists and not c.stable]
    print(f"branch from the {br.hopf.family} Hopf point at {br.hopf.speed_rpm / 1e3:.1f} krpm: "
          f"{len(br.cycles)} orbits, {len(stable)} stable ({min(stable, default=0) / 1e3:.1f}-"
          f"{max(stable, default=0) / 1e3:.1f} krpm), {len(unstable)} unstable ({br.end})")
for f in b.folds:
    print(f"fold at {f['speed_rpm'] / 1e3:.2f} krpm")
for s in b.secondary:
    extra = f", second frequency {s['frequency_hz']:.1f} Hz" if s["kind"] == "neimark-sacker" else ""
    print(f"{s['kind']} at {s['speed_rpm'] / 1e3:.1f} krpm{extra}")
print("flagged branch jumps:", len(b.jumps))
gaps = b.hysteresis()
print("hysteresis between the up and down sweeps:", "none" if not gaps else "")
for g in gaps:
    print(f"  {g['from_rpm'] / 1e3:.0f}-{g['to_rpm'] / 1e3:.0f} krpm: up {g['up_um']:.1f} µm, down {g['down_um']:.1f} µm")

# %%
bifurcation_plots.diagram(b)
plt.show()

# %% [markdown]
# **Reading it.** Below the first Hopf point the settled state is the unbalance-free equilibrium
# (the sweeps carry no unbalance): a fraction of a micrometre. All three Hopf points are
# supercritical, so past the first one the whirl grows from zero amplitude instead of jumping in,
# and below it no whirl can coexist with the stable equilibrium: a run-down gives the whirl back.
# The readout of the two sweeps agrees with that: any gap it reports is of micrometres, not of the
# whirl's tens of micrometres.
#
# Just above the Hopf point the branch makes an S (two folds close together, three orbits coexisting
# between them), and further up the orbit loses stability at a fold, where the branch turns back
# (the baseline's full diagram puts it at 75.5 krpm, [Nonlinear landscape](../nonlinear.md)). Above
# it the settled whirl is quasi-periodic (a second, slow frequency modulates the orbit): the whirl
# does not vanish, which is why the sweep markers keep following the dashed, unstable branch. An
# engineer reads the amplitude from the sweeps (what the rotor does) and the changes of character
# from the branch (why it does it).

# %% [markdown]
# ## 3. The nonlinear map
#
# The settled whirl at top speed over the clearance plane, on a 4 × 4 grid of the paper's domain,
# each point reached by sweeping up from a quarter of the top speed; with the linear screen's min
# log dec at the same points:

# %%
t0 = time.perf_counter()
m = nonlinear_map(design, np.linspace(0.78, 1.65, 4), np.linspace(0.84, 1.40, 4))
summary = m.summary()
print(f"{m.top_pp_um.size} points in {time.perf_counter() - t0:.0f} s")
print("settled whirl at top speed, µm p-p (rows: inner clearance, columns: outer clearance)")
print("inner \\ outer", "  ".join(f"{v:6.2f}" for v in m.y))
for xi, row in zip(m.x, m.top_pp_um):
    print(f"{xi:13.2f}", "  ".join(f"{v:6.1f}" for v in row))
print("linear optimum:", summary["best_linear"])
print("nonlinear optimum:", summary["best_nonlinear"])
print(f"Spearman rank correlation, min log dec vs settled whirl: {summary['spearman_logdec_vs_top_pp']:+.2f}")

# %%
bifurcation_plots.nonlinear_map(m)
plt.show()

# %% [markdown]
# **Reading it.** A positive rank correlation between the min log dec and the whirl amplitude means
# the linear screen ranks the designs *against* their whirl: the design it calls best (least
# unstable) whirls the most. On the baseline the whirl grows mainly with the outer clearance, and
# the linear optimum sits at the largest clearances. That is the paper's linear-first premise failing
# on this rotor; the 41 × 41 version of this map and three rotors are in
# [The premise, measured](../premise.md). A coarse map like this one says where to look; the design
# decision needs the finer grid or a nonlinear-first search (`frb optimize --fidelity steady`).
