"""A rotor written in ROSS, put on floating ring bearings by frbenv, and taken back to ROSS (docs/ross.md).

    python examples/ross_rotor.py [--out DIR] [--quick]          (needs the [ross] extra)

``build_rotor()`` is the rotor of ROSS's tutorial, written in ROSS's own terms: six 250 mm steel
elements of a 50 mm shaft, two 280 mm disks, two constant bearings. The script

1. converts it to a frbenv design with two floating ring bearings replacing ROSS's bearings (the
   rings and the oil of ``examples/bearings/ross_rings.toml``) and writes ``ross_rotor.toml``, which every
   ``frb`` command runs;
2. screens it with frbenv's linear model (ring speeds from the torque balance at each speed);
3. exports it back to ROSS (``to_ross``: rings as point masses, films as speed-dependent bearings
   between the journal, ring and ground nodes) and prints ROSS's damped modes beside frbenv's;
4. runs ROSS's unbalance response of the exported rotor; writes ``ross_vs_frbenv.json``.

The same conversion from the command line::

    frb import-ross examples/ross_rotor.py:build_rotor --bearings examples/bearings/ross_rings.toml --out my.toml
"""
import argparse
import json
import tomllib
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def build_rotor():
    """The ROSS tutorial rotor (ROSS's units: SI), with its own two constant bearings."""
    from frbenv.interop import import_ross
    rs = import_ross()                  # ``import ross`` works too; this one keeps ROSS's banner off stdout
    steel = rs.Material(name="Steel", rho=7810, E=211e9, G_s=81.2e9)
    shaft = [rs.ShaftElement(L=0.25, idl=0.0, odl=0.05, material=steel, shear_effects=True,
                             rotary_inertia=True, gyroscopic=True) for _ in range(6)]
    disks = [rs.DiskElement.from_geometry(n=n, material=steel, width=0.07, i_d=0.05, o_d=0.28) for n in (2, 4)]
    bearings = [rs.BearingElement(n=n, kxx=1e6, kyy=0.8e6, cxx=0, tag=f"bearing {n}") for n in (0, 6)]
    return rs.Rotor(shaft_elements=shaft, disk_elements=disks, bearing_elements=bearings, max_w=6000 * np.pi / 30)


def main(out: Path, quick: bool) -> None:
    import frbenv
    from frbenv.interop import from_ross, ross_unbalance, to_ross
    from frbenv.linear import stability
    from frbenv.linear.system import LinearModel
    out.mkdir(parents=True, exist_ok=True)
    rings = tomllib.loads((HERE / "bearings" / "ross_rings.toml").read_text())
    design = from_ross(build_rotor(), bearings=rings["bearing"], oil=rings["oil"], name=rings["name"],
                       max_speed_rpm=rings["max_speed_rpm"], unbalance=rings["unbalance"], stations=rings["stations"])
    path = out / "ross_rotor.toml"
    design.to_toml(path)
    design = frbenv.load_design(path)                  # what was written loads back, validated
    print(f"{design.name}: {len(design.shaft)} elements, {len(design.disks)} disks, "
          f"{', '.join(b.name for b in design.floating_ring_bearings)} on floating rings; wrote {path}")

    speeds = [3000.0, 6000.0] if quick else [1500.0, 3000.0, 4500.0, 6000.0]
    rotor = to_ross(design, speeds)                    # films tabulated at these speeds
    report = {"design": design.name, "speeds_rpm": speeds, "modes": []}
    for s in speeds:
        band_hz = 3 * s / 60
        ours = stability(design, s, model=LinearModel(reduce=False), max_frequency_hz=band_hz)
        theirs = rotor.run_modal(speed=s * np.pi / 30, num_modes=2 * rotor.ndof, sparse=False)
        lam = np.asarray(theirs.evalues)
        print(f"{s:6.0f} rpm, ring speed ratios {', '.join(f'{e.ring_speed_ratio:.3f}' for e in ours.equilibria)}")
        print("      frbenv: Hz, log dec      ROSS: Hz, log dec")
        for lam_f, f, ld in zip(ours.eigenvalues, ours.frequency_hz, ours.logdec):
            k = int(np.argmin(np.abs(lam - lam_f)))
            f_r, ld_r = lam[k].imag / (2 * np.pi), -2 * np.pi * lam[k].real / lam[k].imag
            print(f"      {f:9.3f} {ld:9.4f}      {f_r:9.3f} {ld_r:9.4f}")
            report["modes"].append({"speed_rpm": s, "frbenv": [float(f), float(ld)], "ross": [float(f_r), float(ld_r)],
                                    "relative_difference": float(abs(lam[k] - lam_f) / abs(lam_f))})
    worst = max(m["relative_difference"] for m in report["modes"])
    print(f"largest relative difference of the eigenvalues: {worst:.1e}")

    nodes, magnitudes, phases = ross_unbalance(design)
    response = rotor.run_unbalance_response(nodes, magnitudes, phases, np.asarray(speeds) * np.pi / 30)
    mid = design.stations["mid_span"] * rotor.number_dof     # ROSS's x DOF of the mid-span node
    amp_um = np.abs(np.asarray(response.forced_resp)[mid]) * 1e6
    report["mid_span_x_amplitude_um"] = amp_um.tolist()
    print("ROSS unbalance response, mid-span x amplitude: "
          + ", ".join(f"{a:.2f} um at {s:.0f} rpm" for a, s in zip(amp_um, speeds)))
    (out / "ross_vs_frbenv.json").write_text(json.dumps(report, indent=1))
    print(f"wrote {out / 'ross_vs_frbenv.json'}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("frb-out/example_ross_rotor"))
    ap.add_argument("--quick", action="store_true", help="two speeds instead of four")
    args = ap.parse_args()
    main(args.out, args.quick)
