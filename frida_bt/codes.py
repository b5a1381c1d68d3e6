"""The registry of failure codes: what a tree may name in ``failure_is``, ``fail_with``, ``exhausted_code``.

Built in: every code of :class:`frida_bt.types.Code`, with its doc.  Behaviours that
record codes of their own register them beside their definition
(``CODES.add("OBJECT_DISTURBED", "...")``); a plugin package registers its codes
from a module named in the entry-point group ``frida_bt.codes`` (loaded on the first
lookup, like behaviours).  ``validate`` checks every code a tree names against this
registry, with a did-you-mean.
"""

from __future__ import annotations

from frida_bt.registry import Registry
from frida_bt.types import Code

CODES: Registry[str] = Registry("failure code", "frida_bt.codes")
"""Failure code -> what it means (one line)."""

_BUILT_IN_DOCS = {
    Code.OBJECT_NOT_FOUND: "perception did not find the object",
    Code.OUT_OF_REACH: "the target is outside the arm's reach",
    Code.NO_CLUSTER: "the object's points could not be clustered",
    Code.NO_PLANE: "no support plane was found",
    Code.NO_GRASP: "no grasp candidate was found",
    Code.NOT_ELONGATED: "the object is not elongated enough for a flat grasp",
    Code.NO_PLACE_POINT: "no free place point was found",
    Code.IK_FAILED: "no joint solution for the pose",
    Code.PLAN_FAILED: "the motion planner found no path",
    Code.CARTESIAN_INCOMPLETE: "a straight-line move covered only part of its path",
    Code.COLLISION: "the arm touched something it should not",
    Code.NO_CONTACT: "a guarded move ended without contact",
    Code.GRASP_FAILED: "the fingers closed on nothing (or the wrong width)",
    Code.GRASP_SLIPPED: "the object slipped out of the fingers",
    Code.NOT_PLACED: "the placed object is not where it should stand",
    Code.CANDIDATES_EXHAUSTED: "every candidate of a try_each failed",
    Code.MISSING_INPUT: "a blackboard input was not written",
    Code.TIMEOUT: "a deadline or budget passed",
    Code.CANCELED: "the run was canceled",
    Code.BACKEND_ERROR: "a backend call failed in a way it does not classify",
    Code.INJECTED: "a scripted fault (fake backends, --inject)",
    Code.GUARD_FAILED: "a guard's condition failed without a failure of its own",
    Code.NOT_RETURNED: "the task's work is done but the arm did not reach its return pose",
    Code.BACKEND_UNAVAILABLE: "a server was not found in time; nothing was sent",
    Code.SERVER_LOST: "the server left while a call to it was open",
    Code.GOAL_REJECTED: "an action server rejected the goal",
    Code.INTERNAL_ERROR: "a bug in frida_bt's own code; the run ends, unretried",
}


def _register_built_ins() -> None:
    names = [v for k, v in vars(Code).items() if not k.startswith("_") and isinstance(v, str)]
    for name in names:
        CODES.add(name, _BUILT_IN_DOCS.get(name, ""))


_register_built_ins()


def is_code(name: str) -> bool:
    """Whether ``name`` is a registered failure code."""
    return name in CODES
