"""Every script in examples/ runs from a fresh process in its quick mode and writes what it says."""
import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
WRITES = {
    "own_rotor.py": ["my_rotor.toml", "campbell.png", "logdec_map.png"],
    "map_and_search.py": ["map_with_search.png"],
    "runup_waterfall.py": ["runup.npz", "waterfall_map.png", "waterfall_3d.png", "regimes.json"],
    "rl_design_policy.py": ["sac_design.zip"],
    "ross_rotor.py": ["ross_rotor.toml", "ross_vs_frbenv.json"],
}
#: examples that need an optional extra: the module that must import, and the extra that brings it
NEEDS = {"rl_design_policy.py": ("stable_baselines3", "rl"), "ross_rotor.py": ("ross", "ross")}


def test_every_example_is_tested():
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == sorted(WRITES)


@pytest.mark.parametrize("script", sorted(WRITES))
def test_example_runs(script, tmp_path):
    if script in NEEDS and not (script == "ross_rotor.py" and os.environ.get("FRBENV_REQUIRE_ROSS") == "1"):
        module, extra = NEEDS[script]
        if importlib.util.find_spec(module) is None:         # found, not imported: the example imports it
            pytest.skip(f"the example needs the [{extra}] extra ({module} is not installed)")
    args = [sys.executable, str(EXAMPLES / script), "--out", str(tmp_path)]
    if script != "own_rotor.py":
        args.append("--quick")
    proc = subprocess.run(args, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    for name in WRITES[script]:
        assert (tmp_path / name).is_file(), name
    assert "wrote" in proc.stdout or "saved" in proc.stdout
