"""The docs site's structure, checked without building it (the build itself, `mkdocs build --strict`,
runs in .ci/run and executes the tutorials): every page of the nav exists, every page and tutorial
of docs/ is in the nav, the tutorials are notebooks kept without outputs, and the [docs] extra
installs what mkdocs.yml uses."""
import re
import tomllib
from pathlib import Path

import pytest

yaml = pytest.importorskip("yaml", reason="PyYAML comes with the [docs] (or [rl]) extra")

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
EXCLUDED = ("hooks", "studies")          # mkdocs.yml's exclude_docs


class _Loader(yaml.SafeLoader):
    """mkdocs.yml's `!ENV [NAME, default]` tag read as its default."""


_Loader.add_constructor("!ENV", lambda loader, node: loader.construct_sequence(node)[-1])


def _config() -> dict:
    return yaml.load((ROOT / "mkdocs.yml").read_text(), Loader=_Loader)


def _nav_pages(nav) -> list[str]:
    out = []
    for item in nav:
        value = next(iter(item.values())) if isinstance(item, dict) else item
        out += _nav_pages(value) if isinstance(value, list) else [value]
    return out


def _generated_pages() -> set[str]:
    """The pages docs/hooks/task_pages.py generates at build time: one per benchmark task id."""
    from frbenv.evaluation.tasks import TASKS
    return {f"envs/tasks/{tid.split('/')[-1]}.md" for tid in TASKS}


def test_every_nav_page_exists_and_every_page_is_in_the_nav():
    pages = _nav_pages(_config()["nav"])
    assert len(pages) == len(set(pages)), "a page is twice in the nav"
    generated = _generated_pages()
    assert generated <= set(pages), "a benchmark task's generated page is not in the nav"
    assert [p for p in pages if not (DOCS / p).is_file() and p not in generated] == []
    on_disk = {p.relative_to(DOCS).as_posix() for p in DOCS.rglob("*.md")} \
        | {p.relative_to(DOCS).as_posix() for p in (DOCS / "tutorials").glob("*.py")}
    on_disk = {p for p in on_disk if not p.startswith(EXCLUDED)}
    assert sorted(on_disk - set(pages)) == []


def test_the_site_is_strict_offline_and_runs_the_tutorials():
    cfg = _config()
    assert cfg["strict"] is True and cfg["theme"]["font"] is False
    assert all(v == "warn" for v in cfg["validation"].values())
    jupyter = next(p["mkdocs-jupyter"] for p in cfg["plugins"] if isinstance(p, dict) and "mkdocs-jupyter" in p)
    assert jupyter["execute"] is True and jupyter["allow_errors"] is False
    assert jupyter["include"] == ["tutorials/*.py"]            # docs/studies/*.py are scripts, not pages
    assert "mkdocs build --strict" in (ROOT / ".ci" / "run").read_text()


def test_tutorials_are_percent_scripts_with_a_title():
    tutorials = sorted((DOCS / "tutorials").glob("*.py"))
    assert len(tutorials) == 3
    for t in tutorials:
        text = t.read_text()
        assert "format_name" not in text or "percent" in text
        assert re.search(r"^# %% \[markdown\]\n# # \S", text, re.M), f"{t.name}: no title cell"
        assert "# %%\n" in text, f"{t.name}: no code cell"
    assert not list((DOCS / "tutorials").glob("*.ipynb")), "notebooks are kept as percent scripts"


def test_the_docs_extra_installs_what_mkdocs_yml_uses():
    extra = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]["docs"]
    names = {re.split(r"[<>=\[;]", r, maxsplit=1)[0].strip() for r in extra}
    assert {"mkdocs", "mkdocs-material", "mkdocstrings", "mkdocstrings-python", "mkdocs-jupyter",
            "jupytext", "ipykernel"} <= names
