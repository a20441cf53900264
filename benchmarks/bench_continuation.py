"""The baseline diagram ``frb bifurcation --speeds 40000:220000``: today's code against an earlier
commit (the pseudo-arclength continuation before its speed-up, 4c9433a, by default; 281b301 is the
natural-parameter continuation), side by side.

    python benchmarks/bench_continuation.py [--rounds 1] [--old-rev 4c9433a] [--old-src DIR]

One BLAS thread, fresh processes alternately (new, old, new, old, ...), each the whole command
(Hopf scan, branch, sweeps, figures, JSON) after one warm-up run of each code (numba caches
compiled); wall and CPU time (user + system of the child) of each. The old code is ``git archive
<old-rev> frbenv`` unpacked in ``--old-src`` (default a temporary folder) unless given. From the JSON
of the last runs: orbits, folds, flagged jumps, the traced frequency's continuity (the largest
relative frequency step of an unflagged step, and against its arclength step for the new code) and
where each branch ends; and the folds and events of the two matched by kind (folds to
``FOLD_TOL_RPM``, events, interpolated between orbits, to ``EVENT_TOL_RPM``), those without a match
listed.
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import resource  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import git_rev, record  # noqa: E402

ARGS = ["bifurcation", "--speeds", "40000:220000", "--json", "--quiet"]
#: a fold of the old run and one of the new are the same within this (rpm; both located on the curve)
FOLD_TOL_RPM = 20.0
#: events (multiplier crossings, interpolated in log|mu| between neighbouring orbits) within this (rpm)
EVENT_TOL_RPM = 1000.0


def _match(old: list[float], new: list[float], tol: float) -> tuple[list, list, list]:
    """(pairs (old, new) within tol, nearest first; old unmatched; new unmatched)."""
    cand = sorted((abs(a - b), i, j) for i, a in enumerate(old) for j, b in enumerate(new) if abs(a - b) <= tol)
    used_i, used_j, pairs = set(), set(), []
    for _, i, j in cand:
        if i not in used_i and j not in used_j:
            used_i.add(i)
            used_j.add(j)
            pairs.append((old[i], new[j]))
    return (sorted(pairs), [v for i, v in enumerate(old) if i not in used_i],
            [v for j, v in enumerate(new) if j not in used_j])


def _compare(old: dict, new: dict) -> list[str]:
    """The folds and the events (by kind; those that change the orbit's stability apart) of two runs."""
    out = []
    fo = sorted(x["speed_rpm"] for x in old["folds"] if "after" in x)
    fn = sorted(x["speed_rpm"] for x in new["folds"] if "after" in x)
    pairs, lo, ln = _match(fo, fn, FOLD_TOL_RPM)
    worst = max((abs(a - b) for a, b in pairs), default=0.0)
    out.append(f"folds: old {len(fo)}, new {len(fn)}, matched {len(pairs)} (largest difference {worst:.2f} rpm, "
               f"tolerance {FOLD_TOL_RPM:g}); old only {[round(v) for v in lo]}, new only {[round(v) for v in ln]}")
    for changes in (True, False):
        for kind in ("neimark-sacker", "period-doubling", "branch point"):
            so = sorted(x["speed_rpm"] for x in old["secondary"]
                        if x["kind"].startswith(kind) and bool(x.get("changes_stability")) == changes)
            sn = sorted(x["speed_rpm"] for x in new["secondary"]
                        if x["kind"].startswith(kind) and bool(x.get("changes_stability")) == changes)
            if not so and not sn:
                continue
            pairs, lo, ln = _match(so, sn, EVENT_TOL_RPM)
            worst = max((abs(a - b) for a, b in pairs), default=0.0)
            out.append(f"{kind} ({'changes the stability' if changes else 'on an unstable orbit'}): old {len(so)}, "
                       f"new {len(sn)}, matched {len(pairs)} (largest difference {worst:.0f} rpm, tolerance "
                       f"{EVENT_TOL_RPM:g}); old only {[round(v) for v in lo]}, new only {[round(v) for v in ln]}")
    return out


def _run(src: Path, out: Path) -> tuple[float, float, dict]:
    """(wall s, CPU s, JSON) of one ``frb bifurcation`` with frbenv from ``src``."""
    env = dict(os.environ, PYTHONPATH=str(src))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "frbenv.cli", *ARGS, "--out", str(out)], capture_output=True,
                          text=True, env=env, cwd=out.parent, timeout=3600)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise RuntimeError(done.stderr[-3000:])
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, json.loads(done.stdout)


def _summary(data: dict) -> list[str]:
    out = []
    for i, b in enumerate(data["branches"]):
        f = [v for v in b["frequency_hz"]]
        rpm = b["speed_rpm"]
        jumps = {j["index"] for j in b.get("jumps", [])}
        steps = [abs(f[k] - f[k - 1]) / f[k - 1] for k in range(1, len(f)) if k not in jumps]
        line = (f"branch {i} ({b.get('origin', 'cold start')}, {b.get('method', 'natural')}): {len(rpm)} orbits "
                f"{min(rpm) / 1e3:.1f}-{max(rpm) / 1e3:.1f} krpm, {len(b.get('folds', []))} folds passed, "
                f"{len(b.get('jumps', []))} flagged jumps; largest unflagged frequency step "
                f"{100 * max(steps, default=0):.2f} %")
        s = b.get("arclength") or []
        if s:
            T0 = 1.0 / f[0]
            ratio = max((abs(1 / f[k] - 1 / f[k - 1]) / T0 / max(s[k] - s[k - 1], 1e-300)
                         for k in range(1, len(f)) if k not in jumps), default=0.0)
            line += f" (period change / arclength step at most {ratio:.2f}, bound 1.0)"
        out.append(line + f"; end: {b['end']}")
    folds = sorted(x["speed_rpm"] for x in data["folds"] if "after" in x)
    if folds:
        out.append("folds at " + ", ".join(f"{v / 1e3:.2f}" for v in folds) + " krpm")
    out.append("secondary: " + "; ".join(f"{s['kind'].split(' (')[0]} {s['speed_rpm'] / 1e3:.2f} krpm"
                                          for s in data["secondary"]))
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--old-rev", default="4c9433a", help="the commit of 'today's code' (4c9433a: pseudo-arclength "
                                                       "before its speed-up; 281b301: natural continuation)")
    ap.add_argument("--old-src", default=None)
    a = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench_cont_"))
    old = Path(a.old_src) if a.old_src else tmp / "old"
    if not a.old_src:
        old.mkdir()
        arch = subprocess.run(["git", "archive", a.old_rev, "frbenv"], cwd=ROOT, capture_output=True, check=True)
        subprocess.run(["tar", "-x", "-C", str(old)], input=arch.stdout, check=True)
    new = ROOT
    for src, name in ((new, "warm-new"), (old, "warm-old")):      # numba caches
        _run(src, tmp / name)
    times = {"new": [], "old": []}
    last = {}
    for r in range(a.rounds):
        for name, src in (("new", new), ("old", old)):
            wall, cpu, data = _run(src, tmp / f"{name}{r}")
            times[name].append((wall, cpu))
            last[name] = data
    med = {k: (statistics.median(w for w, _ in v), statistics.median(c for _, c in v)) for k, v in times.items()}
    lines = [f"- new: {git_rev()}, old: {a.old_rev}; {a.rounds} round(s), "
             "fresh processes alternately after one warm-up run each",
             f"- wall: new {med['new'][0]:.1f} s, old {med['old'][0]:.1f} s (ratio new/old {med['new'][0] / med['old'][0]:.2f}); "
             f"CPU: new {med['new'][1]:.1f} s, old {med['old'][1]:.1f} s (ratio {med['new'][1] / med['old'][1]:.2f})",
             f"- branch work of the new code: {json.dumps(last['new']['branches'][0].get('stats', {}))}",
             f"- branch work of the old code: {json.dumps(last['old']['branches'][0].get('stats', {}))}",
             "- new:"] + [f"  - {x}" for x in _summary(last["new"])] + ["- old:"] + [f"  - {x}" for x in _summary(last["old"])]
    lines += ["- folds and events, old against new:"] + [f"  - {x}" for x in _compare(last["old"], last["new"])]
    record(f"bifurcation: the baseline diagram, {git_rev()} against {a.old_rev}", lines)


if __name__ == "__main__":
    main()
