"""MkDocs hook: the Changelog page is CHANGELOG.md at the repository root (one file, read on GitHub
and packaged beside the code), its links to docs/ pages made relative to the site."""
from pathlib import Path

_ROOT = Path(__file__).resolve().parents[2]


def on_page_markdown(markdown: str, page, config, files) -> str:
    """Replace docs/changelog.md's text with CHANGELOG.md's."""
    if page.file.src_uri != "changelog.md":
        return markdown
    return (_ROOT / "CHANGELOG.md").read_text(encoding="utf-8").replace("](docs/", "](")
