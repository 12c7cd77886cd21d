"""Run a benchmark module with the product packages taken from one tree only (``benchmarks.base``).

Why: the editable install of this checkout puts a finder on ``sys.meta_path`` that maps every
``planner.*`` name (and ``drivers``, ``simulators``, ``station``) to this checkout's files. Run
on an exported base tree, a module the base does not have (``planner.garments`` before it was
written) would silently come from this checkout, mixed with the base's own modules, and a
benchmark's ``try: import … except ImportError`` could not see that the base lacks it. This
bootstrap puts a finder in front of that one which answers those names from the tree alone.

Usage (what ``run_at_ref`` runs): ``python benchmarks/confine.py TREE MODULE [ARGS ...]``.
Nothing but the standard library is imported before the finder is in place.
"""

from __future__ import annotations

import importlib.machinery
import runpy
import sys
from collections.abc import Sequence
from importlib.machinery import ModuleSpec
from types import ModuleType

PRODUCT = ("planner", "drivers", "simulators", "station", "benchmarks")


class TreeOnly:
    """A meta-path finder: product modules from ``tree`` or not at all."""

    def __init__(self, tree: str) -> None:
        self.tree = tree

    def find_spec(self, name: str, path: Sequence[str] | None = None,
                  target: ModuleType | None = None) -> ModuleSpec | None:
        if name.partition(".")[0] not in PRODUCT:
            return None  # everything else as usual
        # a top-level package from the tree; a submodule from its parent's __path__ (the tree's)
        spec = importlib.machinery.PathFinder.find_spec(name, [self.tree] if path is None
                                                        else path, target)
        if spec is None:
            raise ModuleNotFoundError(f"No module named {name!r} in the tree {self.tree}",
                                      name=name)
        return spec


def main(argv: list[str]) -> None:
    tree, module, *args = argv
    sys.path[0] = tree  # was this script's folder, where benchmarks/planner.py would shadow
    sys.meta_path.insert(0, TreeOnly(tree))
    sys.argv = [module, *args]
    runpy.run_module(module, run_name="__main__", alter_sys=True)


if __name__ == "__main__":
    main(sys.argv[1:])
