"""frida_bt: FRIDA's manipulation tasks as YAML behaviour trees on py_trees.

Public API: :func:`load_tree` (a py_trees subtree for a host tree) and
:func:`run` (the tree as a function).  Importing this package needs only
py_trees and PyYAML; heavy libraries load inside their backends.
"""

from __future__ import annotations

__version__ = "0.1.0"

__all__ = ["__version__", "load_tree", "run"]


def __getattr__(name: str):  # noqa: ANN202 - lazy re-export keeps `import frida_bt` cheap
    if name in ("load_tree", "run"):
        from frida_bt import runtime

        return getattr(runtime, name)
    raise AttributeError(name)
