"""Find stage types by name: the registry first, else the module `factory.stages.<name>`.

The choices offered in errors are the modules of `factory/stages/` (listed with pkgutil,
not imported, so listing them stays cheap) plus every registered type.
"""

from __future__ import annotations

import importlib
import importlib.util
import pkgutil

from factory.pipeline import stage as _stage

STAGES_PACKAGE = "factory.stages"


def choices() -> list[str]:
    """Return every stage type name a pipeline may use, sorted."""
    names = set(_stage._REGISTRY)
    spec = importlib.util.find_spec(STAGES_PACKAGE)
    if spec is not None and spec.submodule_search_locations:
        names.update(
            info.name
            for info in pkgutil.iter_modules(spec.submodule_search_locations)
            if not info.name.startswith("_")
        )
    return sorted(names)


def lookup(name: str) -> type[_stage.Stage] | None:
    """Return the stage class registered as `name`, importing its module if needed.

    Returns:
        The class, or None when no registered type and no `factory.stages` module has
        that name.

    Raises:
        ImportError: the module exists but fails to import, or registers no such type.
    """
    cls = _stage._REGISTRY.get(name)
    if cls is not None:
        return cls
    if name not in choices():
        return None
    module = f"{STAGES_PACKAGE}.{name}"
    importlib.import_module(module)
    cls = _stage._REGISTRY.get(name)
    if cls is None:
        raise ImportError(f"module {module} registers no stage type {name!r}")
    return cls
