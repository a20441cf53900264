"""MkDocs hook: the site loads nothing from the network.

mkdocs-jupyter's notebook template adds MathJax and Mermaid from a CDN; the tutorials use neither,
so those script tags are dropped. Any other script, stylesheet or font still fetched from outside
the site is a warning, which fails ``mkdocs build --strict``.
"""
import logging
import re

log = logging.getLogger("mkdocs.hooks.offline")

_CDN_SCRIPT = re.compile(r'<script[^>]*\bsrc="https?://[^"]*(?:mathjax|mermaid)[^"]*"[^>]*>\s*</script>', re.I)
_MERMAID_IMPORT = re.compile(r'<script type="module">(?:(?!</script>).)*?mermaid(?:(?!</script>).)*?</script>',
                             re.I | re.S)
_EXTERNAL = re.compile(r'<(?:script|link|img|iframe)\b[^>]*\b(?:src|href)="(https?:)?//[^"]+"[^>]*>'
                       r'|@import\s+url\(\s*["\']?(?:https?:)?//|import\(\s*["\'](?:https?:)?//', re.I)
_LINK_REL = re.compile(r'\brel="([^"]*)"', re.I)


def on_post_page(output: str, page, config) -> str:
    """Drop the CDN MathJax/Mermaid tags and warn about anything else fetched from outside."""
    output = _MERMAID_IMPORT.sub("", _CDN_SCRIPT.sub("", output))
    for m in _EXTERNAL.finditer(output):
        tag = m.group(0)
        rel = _LINK_REL.search(tag)
        if tag.lower().startswith("<link") and rel and rel.group(1).lower() not in ("stylesheet", "preload",
                                                                                     "modulepreload", "icon"):
            continue                # a plain hyperlink relation (canonical, ...), nothing is loaded
        log.warning("%s loads from outside the site: %s", page.file.src_uri, tag[:160])
    return output
