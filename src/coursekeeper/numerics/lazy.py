"""Lazy re-exports for the package ``__init__`` modules (the SPEC 1 pattern of scientific
Python: names resolve on first use, so importing a subpackage costs only what it uses).

``coursekeeper --help`` and ``import coursekeeper.autopilots.registry`` then do not import
scipy's optimisers, the hull tables or the wave modules they do not need.
"""

from __future__ import annotations

import importlib
import importlib.util


def lazy_exports(package: str, names: dict[str, str]):
    """``__getattr__`` and ``__dir__`` for a package that re-exports ``names`` lazily.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    names : dict of str to str
        Exported name -> the module (absolute) that defines it.

    Returns
    -------
    tuple of callable
        ``(__getattr__, __dir__)`` to assign in the package's namespace.
    """
    namespace = importlib.import_module(package).__dict__

    def __getattr__(name: str):
        module = names.get(name)
        if module is None:  # a submodule (coursekeeper.engine ...) is an attribute too
            if not name.startswith("_") and importlib.util.find_spec(f"{package}.{name}"):
                return importlib.import_module(f"{package}.{name}")
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        namespace[name] = value  # resolved once: later lookups are plain attributes
        return value

    def __dir__():
        return sorted(set(namespace) | set(names))

    return __getattr__, __dir__


__all__ = ["lazy_exports"]
