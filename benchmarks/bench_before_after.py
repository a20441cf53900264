"""The baseline run-up, or the 41 x 41 linear map, before and after a change, side by side: fresh
processes, interleaved.

    git worktree add /tmp/before <rev>
    python benchmarks/bench_before_after.py /tmp/before [--repeat 3] [--label "what changed"] [--map]

Runs bench_runup's default row (baseline 10 → 220 krpm over 2 s, unbalance × 1, default solver) —
or with ``--map`` the baseline's 41 x 41 inner x outer ``logdec_map`` at 220 krpm on 2 threads —
with ``PYTHONPATH`` set to the old checkout and to this one, alternately, each in a fresh process
after a compile run (numba caches warm), and records the best time of each, their ratio and
whether the results are bit-identical (step counts and nose displacement; the map's arrays).

    python benchmarks/bench_before_after.py --write-references REV

checks a refactor bit for bit on this machine: it checks out REV in a temporary git worktree,
writes the outputs of ``tests/data/make_references.py`` (this checkout's script, run on REV's code)
to ``benchmarks/.cache/references-REV.npz``, computes the same outputs with this checkout and
compares every array for equality (exit status 1 if any differs). The committed
``tests/data/references.npz`` is for the cross-machine tolerance tests only.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import record  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CHILD = r"""
import json, sys, time, hashlib
import numpy as np
import frbenv
from frbenv.runup import simulate
d = frbenv.load_design()
r = simulate(d, 10_000, 220_000, 2.0)
x = np.ascontiguousarray(r.displacement("compressor_nose", "x"))
print(json.dumps({"integration_s": r.settings["integration_wall_s"], "steps": r.settings["steps"],
                  "digest": hashlib.sha256(x.tobytes()).hexdigest()[:16], "file": frbenv.__file__}))
"""


CHILD_MAP = r"""
import json, time, hashlib
import numpy as np
import frbenv
from frbenv.linear import logdec_map
d = frbenv.load_design()
gi, go = np.linspace(0.78, 1.65, 41), np.linspace(0.84, 1.40, 41)
logdec_map(d, gi[:2], go[:2], 220_000.0, threads=2)
t0 = time.perf_counter()
m = logdec_map(d, gi, go, 220_000.0, threads=2)
wall = time.perf_counter() - t0
parts = [m.min_logdec, m.power_loss_w, m.limiting_frequency_hz] + [m.family_min_logdec[k] for k in sorted(m.family_min_logdec)]
h = hashlib.sha256(b"".join(np.ascontiguousarray(a).tobytes() for a in parts)
                   + "".join(m.limiting_family.ravel().astype(str)).encode()).hexdigest()[:16]
print(json.dumps({"integration_s": wall, "steps": 1681, "digest": h, "file": frbenv.__file__}))
"""


def run(path: Path, child: str = CHILD) -> dict:
    env = dict(os.environ, PYTHONPATH=str(path), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", child], env=env, cwd="/tmp", capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


CHILD_REFS = r"""
import importlib.util, json, sys
import numpy as np
import frbenv
spec = importlib.util.spec_from_file_location("make_references", sys.argv[1])
mod = importlib.util.module_from_spec(spec); spec.loader.exec_module(mod)
np.savez(sys.argv[2], **mod.compute())
print(json.dumps({"file": frbenv.__file__}))
"""


def write_references(rev: str) -> int:
    """Outputs of make_references.py from REV and from this checkout, on this machine, compared
    for equality; 0 when every array is bit-identical."""
    import numpy as np
    cache = ROOT / "benchmarks" / ".cache"
    cache.mkdir(parents=True, exist_ok=True)
    sha = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", rev], capture_output=True, text=True)
    if sha.returncode:
        raise SystemExit(f"--write-references: {rev!r} is no git revision of {ROOT}")
    sha = sha.stdout.strip()
    tree, out = cache / f"worktree-{sha}", cache / f"references-{sha}.npz"
    script = ROOT / "tests" / "data" / "make_references.py"
    if not tree.exists():
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), sha], check=True,
                       capture_output=True)
    try:
        for path, dest in ((tree, out), (ROOT, cache / "references-now.npz")):
            env = dict(os.environ, PYTHONPATH=str(path))
            got = subprocess.run([sys.executable, "-c", CHILD_REFS, str(script), str(dest)], env=env, cwd="/tmp",
                                 capture_output=True, text=True)
            if got.returncode:
                raise SystemExit(f"make_references on {path} failed:\n{got.stderr[-3000:]}")
            assert Path(json.loads(got.stdout.strip().splitlines()[-1])["file"]).resolve().is_relative_to(path)
    finally:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)], capture_output=True)
    before, after = np.load(out), np.load(cache / "references-now.npz")
    lines = [f"tests/data/make_references.py outputs of git {sha} and of this checkout, one machine, fresh processes:",
             "", "| array | bit-identical | max abs difference |", "|---|---|---|"]
    differ = 0
    for name in sorted(set(before.files) | set(after.files)):
        if name not in before.files or name not in after.files:
            lines.append(f"| {name} | only in {'this checkout' if name in after.files else sha} | – |")
            differ += 1
            continue
        a, b = before[name], after[name]
        same = a.shape == b.shape and a.tobytes() == b.tobytes()
        diff = float(np.abs(a - b).max()) if a.shape == b.shape else float("inf")
        differ += not same
        lines.append(f"| {name} | {same} | {diff:.3g} |")
    lines += ["", f"**{'bit-identical' if not differ else f'{differ} array(s) differ'}** (before: {out.name})."]
    record(f"References before/after (git {sha})", lines)
    return 1 if differ else 0


def main(argv):
    if "-h" in argv or "--help" in argv:
        print(__doc__)
        return
    if "--write-references" in argv:
        i = argv.index("--write-references")
        if i + 1 >= len(argv):
            raise SystemExit("--write-references needs a git revision (e.g. HEAD~1)")
        raise SystemExit(write_references(argv[i + 1]))
    if not argv or argv[0].startswith("-"):
        raise SystemExit(__doc__)
    before = Path(argv[0]).resolve()
    repeat = int(argv[argv.index("--repeat") + 1]) if "--repeat" in argv else 3
    label = argv[argv.index("--label") + 1] if "--label" in argv else ""
    child = CHILD_MAP if "--map" in argv else CHILD
    for p in (before, ROOT):              # compile runs (fill each checkout's numba cache)
        got = run(p, child)
        assert Path(got["file"]).resolve().is_relative_to(p), (got["file"], p)
    res = {"before": [], "after": []}
    for _ in range(repeat):
        res["before"].append(run(before, child))
        res["after"].append(run(ROOT, child))
    tb = [r["integration_s"] for r in res["before"]]
    ta = [r["integration_s"] for r in res["after"]]
    same_steps = len({r["steps"] for r in res["before"] + res["after"]}) == 1
    same_x = len({r["digest"] for r in res["before"] + res["after"]}) == 1
    rev = subprocess.run(["git", "-C", str(before), "rev-parse", "--short", "HEAD"], capture_output=True,
                         text=True).stdout.strip() or str(before)
    if "--map" in argv:
        lines = [f"Baseline 41 x 41 linear map (inner x outer, 220 krpm, 2 threads, in-process), before (git {rev}) "
                 f"and after{': ' + label if label else ''}; fresh processes, interleaved, wall time:", "",
                 "| | map wall s |", "|---|---|",
                 f"| before | {', '.join(f'{t:.2f}' for t in tb)} |", f"| after | {', '.join(f'{t:.2f}' for t in ta)} |",
                 "", f"After / before (best): **{min(ta) / min(tb):.3f}** ({min(tb) / min(ta):.2f}x faster); "
                 f"bit-identical map (min log dec per family and overall, limiting family and frequency, power): {same_x}."]
        record("Baseline 41x41 linear map before/after", lines)
        return
    lines = [f"Baseline 10 → 220 krpm, 2 s, unbalance × 1 (bench_runup's default row), before (git {rev}) and "
             f"after{': ' + label if label else ''}; fresh processes, interleaved, integration wall time:", "",
             "| | integration s | steps |", "|---|---|---|",
             f"| before | {', '.join(f'{t:.2f}' for t in tb)} | {res['before'][0]['steps']} |",
             f"| after | {', '.join(f'{t:.2f}' for t in ta)} | {res['after'][0]['steps']} |", "",
             f"After / before (best): **{min(ta) / min(tb):.3f}**; identical step counts: {same_steps}; "
             f"bit-identical nose displacement: {same_x}."]
    record("Baseline run-up before/after", lines)


if __name__ == "__main__":
    main(sys.argv[1:])
