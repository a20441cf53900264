"""The switch of the ROSS tests: without ROSS they skip, unless FRBENV_REQUIRE_ROSS=1 (set by CI), where a
missing ROSS fails them. Runs whether or not ROSS is installed (ROSS is hidden in the child process)."""
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent

_PYTEST_WITHOUT_ROSS = textwrap.dedent("""
    import importlib.abc, sys
    class _NotInstalled(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] == "ross":
                raise ModuleNotFoundError(f"No module named {name!r}", name=name)
    sys.meta_path.insert(0, _NotInstalled())
    import pytest
    sys.exit(pytest.main(["-q", "-p", "no:cacheprovider", "-p", "no:xdist", sys.argv[1]]))
""")


@pytest.mark.parametrize("require", ["", "1"], ids=["optional", "required"])
def test_missing_ross_skips_or_fails(require, tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "FRBENV_REQUIRE_ROSS"}
    if require:
        env["FRBENV_REQUIRE_ROSS"] = require
    out = subprocess.run([sys.executable, "-c", _PYTEST_WITHOUT_ROSS, str(HERE / "test_ross.py")],
                         capture_output=True, text=True, cwd=tmp_path, env=env, timeout=600)
    if require:
        assert out.returncode != 0 and "frbenv[ross]" in out.stdout, out.stdout[-2000:]
    else:
        # a module skipped whole leaves no test collected: pytest's exit status 5, not a failure (1)
        assert out.returncode in (0, 5) and "1 skipped" in out.stdout and "passed" not in out.stdout, out.stdout[-2000:]
