"""The leaf library: importing this package registers every built-in leaf in ``BEHAVIOURS``.

Registration is explicit and visible here, one import per module; third-party
leaves come in through the ``frida_bt.behaviours`` entry-point group.
"""

from __future__ import annotations

from frida_bt.behaviours import (  # noqa: F401 - imported to register their leaves
    conditions,
    data,
    grasping,
    gripper,
    motion,
    perception,
    placing,
    pouring,
    scene,
    state,
)
from frida_bt.behaviours.base import BEHAVIOURS

__all__ = ["BEHAVIOURS"]
