"""Names a model package exports without importing its model at package import.

A plug is read for its paths and studies (`tethersim -h` reads every plug's studies), and the
model modules import numba, which costs most of a second; so a package's `__init__` names its
public classes here and each module loads on the first use of one of its names.
"""

from __future__ import annotations

import importlib
import sys
from typing import Callable, Iterable, Mapping

__all__ = ["lazy_exports"]


def lazy_exports(package: str, names_by_module: Mapping[str, Iterable[str]]
                 ) -> tuple[Callable[[str], object], Callable[[], list[str]], list[str]]:
    """(__getattr__, __dir__, __all__) for `package`: `names_by_module` maps a submodule
    (relative to the package) to the names it exports."""
    module_of = {name: module for module, names in names_by_module.items() for name in names}

    def __getattr__(name: str):
        module = module_of.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(f"{package}.{module}"), name)

    def __dir__() -> list[str]:
        return sorted(set(module_of) | set(vars(sys.modules[package])))

    return __getattr__, __dir__, sorted(module_of)
