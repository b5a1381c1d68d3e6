"""The live view of a run that fits a terminal: progress, the running branch, the failures so far.

``frida-bt run`` draws it after each tick that changed a status (see
:class:`frida_bt.cli_view.LiveTree`).  Drawing all of a tree (245 nodes for
pick) scrolls off any screen; this view is at most :data:`MAX_LINES` lines
for every tree:

* one progress line: tick, sim time, the phase (the running leaf's behaviour
  type), grasp attempts so far (runs of ``pre_grasp`` nodes), failures so far;
* the running branch: from the root down to each running leaf (a parallel has
  several), the leaf with its type and feedback;
* the leaves that failed so far (with a recorded Failure: a branch choice that
  answers "no" is not a failure), latest first, with how often and their last
  feedback; the oldest are left out, counted, when the screen is full.

The failures are seen by a py_trees visitor as each node is ticked, since a
node's ``.status`` is reset when its parent restarts.
"""

from __future__ import annotations

from dataclasses import dataclass

import py_trees
from py_trees.common import Status

from frida_bt.bench.tree import ATTEMPT_NODE

MAX_LINES = 40
"""Lines the view may take at most: it must fit a terminal of 40 rows for every tree."""

_GLYPH = {Status.RUNNING: "*", Status.SUCCESS: "o", Status.FAILURE: "x", Status.INVALID: "-"}


@dataclass
class Failed:
    """A leaf that failed so far: how often, the last tick it did and its feedback then."""

    path: str
    times: int
    tick: int
    feedback: str


class Progress(py_trees.visitors.VisitorBase):
    """Watch a tree tick: the leaves that failed, and how many grasp attempts ended."""

    def __init__(self, root: py_trees.behaviour.Behaviour, tick: int = 0) -> None:
        """Watch ``root`` from after tick ``tick``: the leaves that ended that tick are counted now."""
        super().__init__(full=False)
        self.paths = _paths(root)
        self.failed: dict[str, Failed] = {}
        self.attempts = 0
        self.tick = tick
        for node in root.iterate():  # added to a tree that already ticked: what that tick ended
            self.run(node)

    def initialise(self) -> None:
        """A tick starts."""
        self.tick += 1

    def run(self, behaviour: py_trees.behaviour.Behaviour) -> None:
        """Note a leaf that ended FAILURE, or an attempt node that ended, in this tick."""
        if behaviour.status not in (Status.SUCCESS, Status.FAILURE) or behaviour.children:
            return
        if behaviour.name == ATTEMPT_NODE:
            self.attempts += 1
        # A leaf that failed with a recorded Failure; a branch choice answering "no" records none.
        if behaviour.status is Status.FAILURE and getattr(behaviour, "failure", None) is not None:
            path = self.paths.get(id(behaviour), behaviour.name)
            seen = self.failed.pop(path, None)  # re-inserted: the dict stays in order of last failure
            self.failed[path] = Failed(path, (seen.times if seen else 0) + 1, self.tick,
                                       behaviour.feedback_message or "")


def render_branch(root: py_trees.behaviour.Behaviour, progress: Progress, tick: int, sim_time: float,
                  width: int = 120, phase_of: dict[type, str] | None = None) -> str:
    """Return the view's text: progress line, running branch, failed leaves; at most MAX_LINES lines."""
    names = phase_of or {}
    running = _running_leaves(root)
    phase = ", ".join(dict.fromkeys(names.get(type(n), type(n).__name__) for n in running)) or "-"
    head = f"tick {tick}  t={sim_time:.2f} s  phase {phase}"
    if any(n.name == ATTEMPT_NODE for n in root.iterate()):
        head += f"  attempts {progress.attempts}"
    head += f"  failed {sum(f.times for f in progress.failed.values())}"
    branch = _branch_lines(root, names)
    lines = [head, *branch]
    failed = list(reversed(progress.failed.values()))
    if failed:
        room = MAX_LINES - len(lines) - 1
        shown = failed if len(failed) <= room else failed[:max(room - 1, 0)]
        lines.append("failed so far (latest first):")
        lines += [f"  x {f.path.rsplit('/', 1)[-1]}" + (f" x{f.times}" if f.times > 1 else "")
                  + f" @{f.tick}: {f.feedback}  ({f.path})" for f in shown]
        if len(shown) < len(failed):
            lines.append(f"  ... and {len(failed) - len(shown)} more")
    return "\n".join(_clip(line, width) for line in lines[:MAX_LINES])


def _branch_lines(root: py_trees.behaviour.Behaviour, names: dict[type, str]) -> list[str]:
    """The root and, below it, every RUNNING child down to the running leaves."""
    top = root.children[0] if getattr(root, "is_tree_root", False) and root.children else root
    lines: list[str] = []

    def walk(node: py_trees.behaviour.Behaviour, depth: int) -> None:
        text = f"{'  ' * depth}[{_GLYPH.get(node.status, '?')}] {node.name}"
        if not node.children:
            feedback = f": {node.feedback_message}" if node.feedback_message else ""
            text += f"  ({names.get(type(node), type(node).__name__)}){feedback}"
        lines.append(text)
        for child in node.children:
            if child.status is Status.RUNNING:
                walk(child, depth + 1)

    walk(top, 0)
    return lines


def _running_leaves(root: py_trees.behaviour.Behaviour) -> list[py_trees.behaviour.Behaviour]:
    if root.status is not Status.RUNNING:
        return []
    if not root.children:
        return [root]
    return [leaf for child in root.children for leaf in _running_leaves(child)]


def _paths(root: py_trees.behaviour.Behaviour) -> dict[int, str]:
    from frida_bt.trace import node_paths

    return node_paths(root)


def _clip(line: str, width: int) -> str:
    """Cut a line to the terminal's width, so that no line wraps into two."""
    return line if len(line) <= width else line[: max(width - 1, 1)] + "…"


def phase_names() -> dict[type, str]:
    """Leaf class -> the short name trees use for it (the phase a running leaf is in)."""
    from frida_bt.behaviours.base import BEHAVIOURS

    return {cls: name for name, cls in BEHAVIOURS.items()}


__all__ = ["MAX_LINES", "Progress", "phase_names", "render_branch"]
