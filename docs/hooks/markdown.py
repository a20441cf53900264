"""MkDocs hook: GitHub's list rule on the site. The pages are written for GitHub too, where a list
may follow a paragraph line directly; Python-Markdown needs a blank line before it, so one is added
(outside code fences) before a list item that follows a plain paragraph line."""
import re

_ITEM = re.compile(r"^(?:[-*+]|\d+\.) \S")
_FENCE = re.compile(r"^\s*(```|~~~)")


def on_page_markdown(markdown: str, page, config, files) -> str:
    """Insert the blank line Python-Markdown needs between a paragraph and a list."""
    out, fenced = [], False
    for line in markdown.split("\n"):
        if _FENCE.match(line):
            fenced = not fenced
        elif not fenced and _ITEM.match(line) and out:
            prev = out[-1]
            if prev.strip() and not prev[0].isspace() and not _ITEM.match(prev) \
                    and not prev.startswith(("|", "#", "<", ">", "!")):
                out.append("")
        out.append(line)
    return "\n".join(out)
