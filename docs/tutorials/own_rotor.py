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
# # Your own rotor to a robust design
#
# From a design file written here to a pair of clearances checked over their manufacturing
# tolerance box, in five steps: write and load the TOML, screen it linearly, search the clearances
# robustly, run the design up through its speed range, and measure its settled whirl at top speed.
# Every number below is printed by this page's own run (the docs build executes it).
#
# The rotor is a small passenger-car turbocharger: a 6 mm compressor stub carrying the wheel, a
# 9 mm shaft between two floating ring bearings 28 mm apart, and a turbine wheel on a hub. It is
# written in the units of the file (m, kg, Pa, °C); [Your own rotor](../design-file.md) explains
# every field.

# %%
import tempfile
import warnings
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import frbenv

# tqdm's notebook progress bars need ipywidgets; the batch runners' bars are off here anyway
warnings.filterwarnings("ignore", message="IProgress not found")

TOML = """
name = "tutorial turbocharger"
max_speed_rpm = 200000

[material]
youngs_modulus_pa = 211e9
poisson_ratio = 0.3
density_kg_m3 = 7810

# compressor stub (wheel bore), shoulder, bearing span, seal land, turbine hub
[[shaft]]
length_m = 0.010
outer_diameter_m = 0.006
[[shaft]]
length_m = 0.010
outer_diameter_m = 0.006
[[shaft]]
length_m = 0.008
outer_diameter_m = 0.009
[[shaft]]
length_m = 0.007
outer_diameter_m = 0.009
[[shaft]]
length_m = 0.007
outer_diameter_m = 0.009
[[shaft]]
length_m = 0.007
outer_diameter_m = 0.009
[[shaft]]
length_m = 0.007
outer_diameter_m = 0.009
[[shaft]]
length_m = 0.008
outer_diameter_m = 0.018
[[shaft]]
length_m = 0.010
outer_diameter_m = 0.022
[[shaft]]
length_m = 0.010
outer_diameter_m = 0.016

[[disk]]
name = "compressor wheel"
node = 1
mass_kg = 0.20
diametral_inertia_kgm2 = 4.0e-5
polar_inertia_kgm2 = 7.5e-5
[[disk]]
name = "thrust collar"
node = 2
mass_kg = 0.025
diametral_inertia_kgm2 = 9e-7
polar_inertia_kgm2 = 1.5e-6
[[disk]]
name = "turbine wheel"
node = 9
mass_kg = 0.40
diametral_inertia_kgm2 = 6.5e-5
polar_inertia_kgm2 = 1.25e-4

[[bearing]]
type = "floating_ring"
name = "compressor_side"
node = 3
journal_radius_m = 0.0045
inner_clearance_m = 15e-6
outer_clearance_m = 45e-6
inner_length_m = 0.005
outer_length_m = 0.0056
ring_outer_radius_m = 0.0081

[[bearing]]
type = "floating_ring"
name = "turbine_side"
node = 7
journal_radius_m = 0.0045
inner_clearance_m = 15e-6
outer_clearance_m = 45e-6
inner_length_m = 0.005
outer_length_m = 0.0056
ring_outer_radius_m = 0.0081

[oil]
grade = "5W-30"
inlet_temperature_c = 100
inlet_pressure_pa = 3e5
inner_film_temperature_rise_k = 20
outer_film_temperature_rise_k = 10

[[unbalance]]
node = 1
magnitude_kgm = 5e-8
phase_deg = 0
[[unbalance]]
node = 9
magnitude_kgm = 1e-7
phase_deg = 180

[stations]
compressor_nose = 0
compressor_bearing = 3
turbine_bearing = 7
turbine_nose = 10
"""
work = Path(tempfile.mkdtemp(prefix="frbenv-tutorial-"))     # the files of this page go here
path = work / "tutorial_rotor.toml"
path.write_text(TOML)
design = frbenv.load_design(path)   # validated: a typo or a unit slip names the file, table and field
print(design.name, "-", len(design.shaft), "shaft elements,", len(design.disks), "disks,",
      len(design.bearings), "floating ring bearings, top speed", design.max_speed_rpm, "rpm")

# %% [markdown]
# A file with a mistake is refused with its place, for example a clearance typed in millimetres:

# %%
try:
    (work / "typo.toml").write_text(TOML.replace("outer_clearance_m = 45e-6", "outer_clearance_m = 0.045", 1))
    frbenv.load_design(work / "typo.toml")
except frbenv.DesignError as exc:
    print(exc)

# %% [markdown]
# ## 1. The linear screen
#
# The damped modes at top speed, with their log decrement (negative: the mode grows) and family:

# %%
from frbenv.linear import campbell, logdec_map, stability

s = stability(design, speed_rpm=design.max_speed_rpm)
for f, ld, whirl, shape in zip(s.frequency_hz, s.logdec, s.whirl, s.shape):
    if f <= design.max_speed_rpm / 60:
        print(f"{f:8.1f} Hz   log dec {ld:+7.3f}   {whirl:8s} {shape}")
print(f"min log dec {s.min_logdec:+.3f}; by family", {k: round(v, 3) for k, v in s.min_logdec_by_family().items()})

# %% [markdown]
# The Campbell diagram shows where each mode's frequency and damping go with speed, and the
# log-dec map the least stable mode's log decrement over the clearance plane (multipliers of the
# nominal clearances, the paper's domain):

# %%
from frbenv import plots

c = campbell(design, np.linspace(0.05, 1.0, 20) * design.max_speed_rpm, n_modes=8)
plots.logdec_vs_speed(c)
plt.show()

inner = np.linspace(0.78, 1.65, 9)
outer = np.linspace(0.84, 1.40, 8)
m = logdec_map(design, inner=inner, outer=outer, speed_rpm=design.max_speed_rpm)
plots.logdec_map(m)
plt.show()
print(f"{m.min_logdec.size} points in {m.wall_s:.1f} s; linear optimum: inner {m.best['inner']:.3f}, "
      f"outer {m.best['outer']:.3f}, min log dec {m.best['value']:+.3f} ({m.best['family']})")

# %% [markdown]
# ## 2. A robust design over a ± 0.05 tolerance box
#
# Clearances vary from part to part. The robust search (StableOPT) maximises the *worst* min log
# dec over a ± 0.05 box around each candidate, and then evaluates the box's four corners (MM, MX,
# XM, XX: first letter inner, second outer; M minimum, X maximum) and its centre:

# %%
import surrogate
from frbenv.linear import evaluate_point

TOP = design.max_speed_rpm


def min_logdec(x):
    return evaluate_point(design, {"inner": x[0], "outer": x[1]}, TOP).min_logdec


robust = surrogate.optimize(min_logdec, [(0.78, 1.65), (0.84, 1.40)], method="robust", tolerance=0.05,
                            budget=15, seed=0, names=("inner", "outer"))
r = robust.extra["robust"]                 # the robust design as plain data: centre, box, corners
print("robust centre:", {k: round(v, 3) for k, v in r["x"].items()})
print(f"predicted worst case {r['worst_case']:+.3f}; measured min log dec at the corners and the centre:")
for name, value in r["measured"].items():
    corner = {k: round(v, 3) for k, v in r["corners"][name].items()}
    print(f"  {name:6s} {corner}  {value:+.3f}")
print(f"measured worst case {robust.y:+.3f} after {robust.n_evaluations} evaluations")

# %% [markdown]
# ## 3. A run-up and its waterfall
#
# The linear screen says whether the equilibrium is stable; a run-up shows what the rotor does
# instead. Here the robust design is integrated from 10 krpm to top speed in 1 s on its nonlinear
# films (free rings, unbalance, gravity), and the waterfall of the compressor-nose displacement
# names the regimes it passes through:

# %%
from frbenv.plots.runup import displacement_vs_speed, waterfall_map
from frbenv.runup import simulate
from frbenv.spectra import analyse

chosen = design.with_clearances(**r["x"])
run = simulate(chosen, start_rpm=10_000, stop_rpm=TOP, duration_s=1.0)
spectra = analyse(run)
print(f"run-up in {run.wall_s:.1f} s; contact: {run.contact}")
for bearing, films in run.max_eccentricity.items():
    print(f"  {bearing}: peak eccentricity inner {films['inner']:.2f}, outer {films['outer']:.2f}")
print("\n".join(spectra.regimes.describe()))

fig, ax = plt.subplots(figsize=(7.5, 4.5))
waterfall_map(spectra.waterfall, ax=ax, regimes=spectra.regimes)
plt.show()
displacement_vs_speed([spectra.envelope], normalise=False, labels=["robust design"])
plt.show()

# %% [markdown]
# ## 4. The nonlinear check: the settled whirl at top speed
#
# A run-up's amplitude depends on its ramp. The settled whirl does not: the unbalance-free state,
# swept up from a quarter of the top speed, integrated at each speed until its orbit size at the
# compressor nose stops changing (a measurement with its uncertainty). Here it is measured at the
# robust design and at the linear optimum:

# %%
from frbenv.bifurcation.maps import steady_point

for label, point in [("robust design", r["x"]),
                     ("linear optimum", {"inner": m.best["inner"], "outer": m.best["outer"]})]:
    w = steady_point(design, point, TOP, station="compressor_nose")
    hopf = w["first_hopf_rpm"]      # the scan starts at 10 % of the top speed; NaN: unstable already there
    onset = f"{hopf / 1000:.1f} krpm" if np.isfinite(hopf) else f"below {0.1 * TOP / 1000:.0f} krpm"
    where = {k: round(v, 3) for k, v in point.items()}
    print(f"{label:15s} {where}: settled whirl {w['top_pp_um']:.1f} ± {w['top_uncertainty_um']:.1f} µm p-p, "
          f"first Hopf point {onset}, max film eccentricity {w['max_eccentricity']:.2f}")

# %% [markdown]
# ## What to read from it
#
# * The file is checked as it loads; the errors name the field, so a unit slip is caught before any
#   analysis runs.
# * On this rotor, as on the baseline, every point of the clearance domain is linearly unstable at
#   top speed (negative min log dec): the linear screen ranks designs, it does not certify one.
# * The robust search reports the worst of the tolerance corners it measured: the figure to carry
#   into the drawing's clearance tolerance.
# * A screen at one speed sees one speed. The run-up and the Hopf scan show that the large inner
#   clearance the top-speed screen prefers makes this rotor whirl from low speed on; the
#   [Environments](../rl.md) reward can take the worst log dec over several speeds (`speeds=`), and
#   `frb optimize --fidelity steady` searches on the whirl itself.
# * The settled whirl says what the instability costs, against the clearances. Whether the linear
#   optimum also has the smallest whirl is what the last cell measures; on the baseline it has nearly
#   the largest ([The premise, measured](../premise.md)).
