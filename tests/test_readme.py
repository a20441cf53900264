"""The Python blocks of the README and of Getting started (docs/getting-started.md) run as written
(only the map grid and the run-up duration are shrunk to keep the suite fast), every subcommand of
their command lists exists, and the README stays short (at most 10 KB)."""
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
GUIDE = (ROOT / "docs" / "getting-started.md").read_text()
BLOCKS = re.findall(r"```python\n(.*?)```", README + GUIDE, re.S)
SHRINK = [("np.linspace(0.78, 1.65, 41)", "np.linspace(0.78, 1.65, 5)"),
          ("np.linspace(0.84, 1.40, 41)", "np.linspace(0.84, 1.40, 4)"),
          ("duration_s=2.0", "duration_s=0.2")]


def test_readme_has_the_api_and_rl_blocks():
    assert len(BLOCKS) >= 2 and any("logdec_map(" in b for b in BLOCKS) and any("gym.make" in b for b in BLOCKS)
    assert len(README.encode()) <= 10_000


def _listed(text):
    """Subcommands named at the start of a line of the page's command lists ("frb a | b | c")."""
    return {w for line in re.findall(r"^frb ([\w-]+(?: \| [\w-]+)*)", text, re.M) for w in line.split(" | ")}


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_python_block_runs(index, tmp_path):
    code = BLOCKS[index]
    for old, new in SHRINK:
        code = code.replace(old, new)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]


@pytest.mark.parametrize("page", ["README", "getting-started"])
def test_readme_commands_exist(page):
    from frbenv.cli import build_parser
    listed = _listed(README if page == "README" else GUIDE)
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    assert listed == set(sub.choices), listed ^ set(sub.choices)


def test_relative_links_in_readme_and_docs_exist():
    """Every relative link of the README and docs/ reaches a file, or a page the docs build generates
    (docs/hooks/task_pages.py: one page per benchmark task id)."""
    from frbenv.evaluation.tasks import TASKS
    root = Path(__file__).resolve().parents[1]
    generated = {(root / "docs" / "envs" / "tasks" / f"{t.split('/')[-1]}.md").resolve() for t in TASKS}
    for doc in [root / "README.md", *sorted((root / "docs").rglob("*.md"))]:
        for target in re.findall(r"\]\(([^)#\s]+)", doc.read_text()):
            if "://" in target:
                continue
            path = doc.parent / target
            assert path.exists() or path.resolve() in generated, f"{doc.name}: broken link {target}"
