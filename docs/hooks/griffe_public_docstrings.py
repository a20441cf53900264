"""Griffe extension for the docs build: a public function or class without a docstring is a
warning, so ``mkdocs build --strict`` fails on it.

Public means named in its module's ``__all__`` and defined in that module (not re-exported), the
rule of tests/test_docstrings.py, here read statically by Griffe from the source.
"""
import griffe

logger = griffe.get_logger("griffe_public_docstrings")


class PublicDocstrings(griffe.Extension):
    """Warn on every undocumented public function or class of a loaded package."""

    def on_package(self, *, pkg: griffe.Module, **kwargs) -> None:
        """Walk the package's modules once it is loaded."""
        for name, obj in _undocumented(pkg):
            logger.warning("%s: public %s without a docstring (%s:%s)", name, obj.kind.value,
                           obj.relative_filepath, obj.lineno)


def _undocumented(module: griffe.Module):
    for name in sorted(module.exports or ()):
        obj = module.members.get(name)
        if obj is None or obj.is_alias or obj.kind not in (griffe.Kind.FUNCTION, griffe.Kind.CLASS):
            continue
        if obj.docstring is None or not obj.docstring.value.strip():
            yield obj.path, obj
    for sub in module.modules.values():
        if not sub.is_alias:
            yield from _undocumented(sub)
