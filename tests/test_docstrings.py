"""Every public function and class (named in a module's ``__all__`` and defined there) has a
docstring: the API reference is generated from them (issue 29)."""
import dataclasses
import importlib
import inspect
import pkgutil

import pytest

import agents
import frbenv
import surrogate


#: the top-level modules of the optional extras ([ui], [rl], [dask], [ross], [docs]): a module needing a
#: missing one is left out (the [dev] install of CI has them all, so there every module is walked)
OPTIONAL = {"dash", "plotly", "flask", "torch", "stable_baselines3", "yaml", "dask", "distributed", "ross"}


def _public():
    for pkg in (frbenv, surrogate, agents):
        for m in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
            if m.name.endswith("__main__"):
                continue
            try:
                mod = importlib.import_module(m.name)
            except ImportError as exc:          # an optional extra (Dash, torch, SB3, ...) not installed
                if (exc.name or "").split(".")[0] in OPTIONAL:
                    continue
                raise AssertionError(f"{m.name} does not import: {exc}") from exc
            for name in getattr(mod, "__all__", ()):
                obj = getattr(mod, name, None)
                if (inspect.isfunction(obj) or inspect.isclass(obj)) and obj.__module__ == mod.__name__:
                    yield f"{m.name}.{name}", obj


def _documented(obj) -> bool:
    """A docstring of its own: a dataclass's generated ``Name(field: type, ...)`` does not count
    (the docs build reads the source, where there is none)."""
    doc = inspect.getdoc(obj)
    if inspect.isclass(obj) and doc and doc.startswith(f"{obj.__name__}(") and "__doc__" in vars(obj) \
            and dataclasses.is_dataclass(obj):
        return False
    return bool(doc)


def test_every_public_function_and_class_has_a_docstring():
    objs = dict(_public())
    assert len(objs) > 200                         # the walk found the API, not nothing
    assert [n for n, o in objs.items() if not _documented(o)] == []


def test_the_check_sees_a_missing_docstring():
    def undocumented():
        pass
    assert not inspect.getdoc(undocumented)
    with pytest.raises(AssertionError):
        assert [n for n, o in {"x": undocumented}.items() if not _documented(o)] == []

    @dataclasses.dataclass
    class Plain:
        x: float
    assert inspect.getdoc(Plain) and not _documented(Plain)     # the generated signature is no docstring
