"""Generate ROSS reference eigenvalues for the frbenv Timoshenko FE rotor (docs/validation.md §7).

ROSS (``ross-rotordynamics`` on PyPI, https://github.com/petrobras/ross) is NOT a dependency of
frbenv: it lives in its own virtual environment, and this script freezes its answers into
``tests/frbenv/data/ross_reference.json`` so that the test suite can compare against them.

How to run (from the repository root)::

    python3 -m venv /work/rossvenv
    /work/rossvenv/bin/pip install ross-rotordynamics "plotly<6"      # ross imports need plotly<6
    /work/rossvenv/bin/python benchmarks/ross_reference.py \
        [tests/frbenv/data/ross_linear_rotor.toml] [--out tests/frbenv/data/ross_reference.json]

The rotor is rebuilt in ROSS from the frbenv design file (docs/design-file.md) with ``tomllib``:
one ``ShaftElement`` per ``[[shaft]]`` (Timoshenko: shear with the Cowper factor, rotary inertia,
gyroscopics), one ``DiskElement`` per ``[[disk]]``, one constant-coefficient ``BearingElement`` per
``[[bearing]]`` of ``type = "linear"`` (fluid-film bearings are rejected: ROSS cannot model them
the frbenv way). ``run_modal`` uses the dense solver (``sparse=False``, ``scipy.linalg.eig`` of
the full state matrix), so every mode is exact to round-off.

Only the standard library, numpy and ross are used, so the module can also be imported by
``benchmarks/ross_timing.py`` (``build_rotor``, ``import_ross``).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import platform
import sys
import tomllib
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DEFAULT_TOML = REPO / "tests" / "frbenv" / "data" / "ross_linear_rotor.toml"
DEFAULT_OUT = REPO / "tests" / "frbenv" / "data" / "ross_reference.json"

SPEEDS_RPM = (0.0, 60_000.0, 120_000.0, 220_000.0)
F_MAX_HZ = 3000.0
MIN_MODES = 12
G_STANDARD = 9.80665  # m/s^2, used for our own static check (ROSS's run_static uses 9.8065)


def import_ross():
    """Import ross with its import-time chatter (ccp/CoolProp REFPROP banner) sent to stderr.

    The banner is written to file descriptor 1 by a C library, so ``contextlib.redirect_stdout``
    is not enough: fd 1 is pointed at fd 2 for the duration of the import.
    """
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import ross  # noqa: F401
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
    import ross

    return ross


def load_toml(path: str | Path) -> dict:
    """Read a frbenv design file."""
    with open(path, "rb") as fh:
        return tomllib.load(fh)


def _material(rs, raw: dict, name: str):
    return rs.Material(
        name=name,
        rho=float(raw["density_kg_m3"]),
        E=float(raw["youngs_modulus_pa"]),
        Poisson=float(raw["poisson_ratio"]),
    )


def build_rotor(design: dict, rs=None, bearings: bool = True):
    """Build the ROSS rotor of a frbenv design dictionary (as loaded by ``tomllib``).

    Parameters
    ----------
    design : dict
        Parsed design file (docs/design-file.md).
    rs : module, optional
        The imported ``ross`` module (imported quietly when omitted).
    bearings : bool, optional
        False builds the free-free rotor (no bearing elements).

    Returns
    -------
    ross.Rotor
    """
    if rs is None:
        rs = import_ross()
    steel = _material(rs, design["material"], "frbenv_material")
    shaft = []
    for i, el in enumerate(design["shaft"]):
        mat = steel
        if "material" in el:
            mat = _material(rs, {**design["material"], **el["material"]}, f"frbenv_material_{i}")
        shaft.append(
            rs.ShaftElement(
                L=float(el["length_m"]),
                idl=float(el.get("inner_diameter_m", 0.0)),
                odl=float(el["outer_diameter_m"]),
                material=mat,
                n=i,
                shear_effects=True,
                rotary_inertia=True,
                gyroscopic=True,
                shear_method_calc="cowper",
            )
        )
    disks = [
        rs.DiskElement(
            n=int(d["node"]),
            m=float(d["mass_kg"]),
            Id=float(d["diametral_inertia_kgm2"]),
            Ip=float(d["polar_inertia_kgm2"]),
            tag=f"disk_{i}",
        )
        for i, d in enumerate(design.get("disk", []))
    ]
    brgs = []
    if bearings:
        for i, b in enumerate(design.get("bearing", [])):
            if b.get("type") != "linear":
                raise ValueError(
                    f"bearing {i} ({b.get('name')!r}): type {b.get('type')!r} cannot be rebuilt in "
                    "ROSS; only type = \"linear\" bearings are supported by this script"
                )
            k = b["stiffness_n_m"]
            c = b["damping_ns_m"]
            # ROSS assembles [[kxx, kxy], [kyx, kyy]] as given (row = force, column = displacement)
            # into K of  M q'' + (C + Omega G) q' + K q = f, i.e. the force on the shaft is -K q:
            # the same convention and layout as frbenv's stiffness_n_m.
            brgs.append(
                rs.BearingElement(
                    n=int(b["node"]),
                    kxx=float(k[0][0]), kxy=float(k[0][1]), kyx=float(k[1][0]), kyy=float(k[1][1]),
                    cxx=float(c[0][0]), cxy=float(c[0][1]), cyx=float(c[1][0]), cyy=float(c[1][1]),
                    tag=str(b.get("name", f"bearing{i}")),
                )
            )
    return rs.Rotor(shaft_elements=shaft, disk_elements=disks, bearing_elements=brgs)


def rpm_to_rad_s(rpm: float) -> float:
    return rpm * 2.0 * math.pi / 60.0


def _modes(modal, f_max_hz: float, min_modes: int) -> tuple[list, list]:
    """Lateral and non-lateral (axial/torsional) damped modes with wd > 0 from a ModalResults."""
    whirl = modal.whirl_direction()
    lateral, other = [], []
    for i in range(len(modal.wd)):
        wd = float(modal.wd[i])
        if wd <= 0.0:
            continue
        lam = complex(modal.evalues[i])
        shape = modal.shapes[i]
        rec = {
            "wd_hz": wd / (2 * math.pi),
            "wn_hz": float(modal.wn[i]) / (2 * math.pi),
            "log_dec": float(modal.log_dec[i]),
            "damping_ratio": float(modal.damping_ratio[i]),
            "eigenvalue": [lam.real, lam.imag],
        }
        if shape.mode_type == "Lateral":
            rec["whirl"] = str(whirl[i])
            rec["kappa_nodes"] = [round(float(o.kappa), 6) for o in shape.orbits]
            lateral.append(rec)
        else:
            rec["mode_type"] = shape.mode_type
            other.append(rec)
    # nearly coincident eigenvalues (e.g. a local turbine-wheel mode in the two planes): their
    # eigenvectors, hence whirl labels, are set by tiny couplings; tests should not compare whirl
    lams = np.array([complex(*r["eigenvalue"]) for r in lateral])
    for j, rec in enumerate(lateral):
        sep = np.abs(np.delete(lams, j) - lams[j]).min() / abs(lams[j]) if len(lams) > 1 else np.inf
        rec["relative_separation"] = float(sep)
        rec["near_degenerate"] = bool(sep < 1e-3)
    n_keep = max(min_modes, sum(1 for r in lateral if r["wd_hz"] <= f_max_hz))
    return lateral[:n_keep], [r for r in other if r["wd_hz"] <= f_max_hz]


def _lateral_eigs_4dof(rotor, speed, rs_utils):
    """Eigenvalues (wd > 0) of the lateral-only (4 DOF/node) model, for the 6-vs-4 DOF check."""
    r4 = rs_utils.convert_6dof_to_4dof(rotor)
    A = r4.A(speed=speed)
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag > 0.0]
    return np.sort_complex(lam), r4


def free_free(design: dict, rs, rs_utils, f_max_hz: float, min_modes: int) -> dict:
    """Undamped free-free bending frequencies of the rotor without bearings (speed 0)."""
    from scipy import linalg as sla

    rotor = build_rotor(design, rs, bearings=False)
    M4 = rs_utils.remove_dofs(rotor.M())
    K4 = rs_utils.remove_dofs(rotor.K(0))
    w2 = sla.eigh(K4, M4, eigvals_only=True)
    w = np.sqrt(np.clip(w2, 0.0, None))
    scale = w.max()
    rigid = w < 1e-6 * scale
    flex = w[~rigid]
    # every bending mode appears twice (x-z and y-z planes): keep one of each pair
    pairs = flex.reshape(-1, 2)
    pair_spread = float(np.max(np.abs(pairs[:, 0] - pairs[:, 1]) / pairs[:, 0]))
    f = pairs[:, 0] / (2 * math.pi)
    n_keep = max(min_modes, int(np.sum(f <= f_max_hz)))
    # cross-check against ROSS's own run_modal on the free-free rotor
    modal = rotor.run_modal(speed=0.0, num_modes=2 * rotor.ndof, sparse=False)
    lat = [
        modal.wd[i] / (2 * math.pi)
        for i in range(len(modal.wd))
        if modal.wd[i] > 1.0 and modal.shapes[i].mode_type == "Lateral"
    ]
    lat = np.array(lat[: 2 * n_keep]).reshape(-1, 2)[:, 0]
    rel = float(np.max(np.abs(lat - f[: len(lat)]) / f[: len(lat)]))
    return {
        "description": (
            "undamped bending natural frequencies of the rotor without bearings at speed 0 "
            "(generalised symmetric eigenproblem K phi = w^2 M phi on ROSS's lateral 4-DOF/node M, K; "
            "each value is a degenerate pair, x-z and y-z planes); 4 rigid-body modes removed"
        ),
        "n_rigid_body_modes": int(np.sum(rigid)),
        "frequency_hz": [float(v) for v in f[:n_keep]],
        "max_relative_pair_split": pair_spread,
        "max_relative_diff_vs_ross_run_modal": rel,
    }


def static_checks(design: dict, rotor, rs, rs_utils) -> dict:
    """Gravity statics: ROSS run_static reactions, and deflection on the linear bearings."""
    rotor.run_static()
    names = {int(b["node"]): str(b.get("name", f"bearing{i}")) for i, b in enumerate(design.get("bearing", []))}
    # ROSS keys its reactions by node ("node_6") or by the tag of an internal auxiliary bearing
    reactions = {
        names.get(int(k.split("_")[1]), k): float(v) for k, v in rotor.bearing_forces_nodal.items()
    }
    # deflection on the actual (cross-coupled) linear bearings, gravity along -y, consistent loads
    M4 = rs_utils.remove_dofs(rotor.M())
    K4 = rs_utils.remove_dofs(rotor.K(0))
    grav = np.zeros(len(M4))
    grav[1::4] = -G_STANDARD
    f = M4 @ grav
    q = np.linalg.solve(K4, f)
    nodes = {}
    stations = design.get("stations", {})
    for name, node in stations.items():
        nodes[name] = {
            "node": int(node),
            "x_m": float(q[4 * node]),
            "y_m": float(q[4 * node + 1]),
            "alpha_rad": float(q[4 * node + 2]),
            "beta_rad": float(q[4 * node + 3]),
        }
    brg_forces = {}
    for b in design.get("bearing", []):
        n = int(b["node"])
        k = np.array(b["stiffness_n_m"], dtype=float)
        fb = -k @ q[4 * n : 4 * n + 2]
        brg_forces[b["name"]] = {"fx_n": float(fb[0]), "fy_n": float(fb[1])}
    return {
        "ross_run_static": {
            "description": (
                "ROSS Rotor.run_static(): rigid supports (kxx = kyy = 1e20 N/m) at the bearing "
                "nodes, gravity g = 9.8065 m/s^2 (ROSS's value) along -y applied as M @ g "
                "(consistent loads); reaction forces (N, positive = upward force on the rotor)"
            ),
            "bearing_reaction_n": reactions,
            "shaft_weight_n": float(rotor.w_shaft),
        },
        "linear_bearing_deflection": {
            "description": (
                "solve K q = M g on ROSS's lateral 4-DOF/node matrices with the linear bearings of "
                "the design, g = 9.80665 m/s^2 along -y (gravity vector = -g on every y DOF, "
                "consistent nodal loads M @ g); bearing forces on the shaft = -K_b q"
            ),
            "g_m_s2": G_STANDARD,
            "total_gravity_force_y_n": float(f[1::4].sum()),
            "stations": nodes,
            "bearing_force_on_shaft": brg_forces,
        },
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("toml", nargs="?", default=str(DEFAULT_TOML))
    ap.add_argument("--out", default=str(DEFAULT_OUT))
    args = ap.parse_args(argv)

    rs = import_ross()
    import ross.utils as rs_utils
    import scipy

    design = load_toml(args.toml)
    rotor = build_rotor(design, rs)

    speeds = []
    max_6_vs_4 = 0.0
    for rpm in SPEEDS_RPM:
        w = rpm_to_rad_s(rpm)
        modal = rotor.run_modal(speed=w, num_modes=2 * rotor.ndof, sparse=False)
        lateral, other = _modes(modal, F_MAX_HZ, MIN_MODES)
        # lateral and axial/torsional DOFs are uncoupled (no axial load, no torque): the lateral
        # eigenvalues of the 6-DOF model must equal those of the 4-DOF model
        lam4, _ = _lateral_eigs_4dof(rotor, w, rs_utils)
        for rec in lateral:
            lam = complex(*rec["eigenvalue"])
            d = np.min(np.abs(lam4 - lam)) / abs(lam)
            max_6_vs_4 = max(max_6_vs_4, float(d))
        speeds.append(
            {
                "speed_rpm": rpm,
                "speed_rad_s": w,
                "n_lateral_modes_le_3000hz": sum(1 for r in lateral if r["wd_hz"] <= F_MAX_HZ),
                "modes": lateral,
                "axial_torsional_modes": other,
            }
        )
        print(
            f"{rpm:>9.0f} rpm: "
            + ", ".join(f"{r['wd_hz']:.2f}Hz/{r['log_dec']:.4f}/{r['whirl'][0]}" for r in lateral),
            file=sys.stderr,
        )

    out = {
        "description": (
            "ROSS reference modal results for tests/frbenv/data/ross_linear_rotor.toml "
            "(docs/validation.md §7): damped lateral modes with positive damped frequency, up to "
            f"{F_MAX_HZ:.0f} Hz (at least {MIN_MODES}), sorted by damped frequency"
        ),
        "metadata": {
            "ross_version": rs.__version__,
            "numpy_version": np.__version__,
            "scipy_version": scipy.__version__,
            "python_version": platform.python_version(),
            "machine": platform.machine(),
            "date_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            "command": "/work/rossvenv/bin/python benchmarks/ross_reference.py "
            + " ".join(Path(a).as_posix() if not a.startswith("-") else a for a in (argv or sys.argv[1:])),
            "design_file": "tests/frbenv/data/ross_linear_rotor.toml",
            "speeds_rpm": list(SPEEDS_RPM),
            "speeds_rad_s": [rpm_to_rad_s(r) for r in SPEEDS_RPM],
            "f_max_hz": F_MAX_HZ,
            "solver": "Rotor.run_modal(speed, num_modes=2*ndof, sparse=False): scipy.linalg.eig of "
            "the full first-order state matrix A = [[0, I], [-M^-1 K, -M^-1 (C + speed*G)]]",
            "ross_elements": (
                "ShaftElement(L, idl, odl, material, shear_effects=True, rotary_inertia=True, "
                "gyroscopic=True, shear_method_calc='cowper'); DiskElement(n, m, Id, Ip); "
                "BearingElement(n, kxx, kxy, kyx, kyy, cxx, cxy, cyx, cyy) constant; "
                "Material(rho=7810, E=211e9, Poisson=0.3) -> G = E/(2(1+nu))"
            ),
            "max_relative_diff_lateral_eigenvalues_6dof_vs_4dof": max_6_vs_4,
            "conventions": {
                "dof_order": (
                    "ROSS 2.x: 6 DOF per node [x, y, z, alpha, beta, theta], global index 6*node+k; "
                    "the lateral subset [x, y, alpha, beta] (alpha = -dy/dz about x, beta = dx/dz "
                    "about y) is frbenv's [x, y, theta_x, theta_y]. Axial (z) and torsional "
                    "(theta) DOFs are uncoupled from the lateral ones here (no axial force/torque) "
                    "and their modes are listed separately under axial_torsional_modes."
                ),
                "equation_of_motion": "M q'' + (C + speed*G) q' + K q = f",
                "bearing_coefficients": (
                    "K_b = [[kxx, kxy], [kyx, kyy]] added to K as given (no transpose): force on "
                    "the shaft Fx = -(kxx x + kxy y) - (cxx x' + cxy y'), Fy = -(kyx x + kyy y) - "
                    "(cyx x' + cyy y'); same as frbenv stiffness_n_m / damping_ns_m"
                ),
                "rotation": "speed > 0 spins from +x toward +y (the disk G has G[alpha,beta] = +Ip)",
                "log_dec": (
                    "ROSS: zeta = -Re(lam)/|lam|, log_dec = 2 pi zeta / sqrt(1 - zeta^2) = "
                    "-2 pi Re(lam)/Im(lam), identical to docs/architecture.md"
                ),
                "wn_wd": "wn = |lam|, wd = Im(lam) (Hz here: divided by 2 pi)",
                "whirl": (
                    "per node orbit from the eigenvector's x, y components: diff = arg(v_y) - "
                    "arg(v_x) wrapped to (-pi, pi]; 0 < diff < pi -> Backward (kappa < 0), "
                    "otherwise Forward (kappa > 0; diff exactly 0 or pi gives kappa = 0, "
                    "which ROSS labels Backward). Mode whirl: Forward if every node is Forward, "
                    "Backward if every node is Backward, else Mixed. kappa_nodes = signed "
                    "minor/major axis ratio at nodes 0..N. near_degenerate: another lateral "
                    "eigenvalue within 1e-3 relative (relative_separation), whirl label not robust."
                ),
                "mode_type": (
                    "ROSS Shape._classify: Axial/Torsional if > 90 % of the eigenvector DOFs with "
                    "|v|/||v|| > 0.08 are z (resp. theta) DOFs, else Lateral"
                ),
            },
        },
        "rotor": {
            "mass_kg": float(rotor.m),
            "shaft_mass_kg": float(rotor.m_shaft),
            "disk_mass_kg": float(rotor.m_disks),
            "length_m": float(rotor.L),
            "cg_from_nose_m": float(rotor.CG),
            "polar_inertia_kgm2": float(rotor.Ip),
            "transverse_inertia_about_cg_kgm2": float(rotor.It),
            "ndof_ross_6dof": int(rotor.ndof),
            "elements": [
                {
                    "n": sh.n,
                    "L_m": sh.L,
                    "idl_m": sh.idl,
                    "odl_m": sh.odl,
                    "kappa_cowper": float(sh.kappa),
                    "phi": float(sh.phi),
                    "mass_kg": float(sh.m),
                }
                for sh in rotor.shaft_elements
            ],
        },
        "speeds": speeds,
        "free_free": free_free(design, rs, rs_utils, F_MAX_HZ, MIN_MODES),
        "static": static_checks(design, rotor, rs, rs_utils),
    }
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
