"""Small meshes for tests and examples of a team's own objects, as Wavefront OBJ text."""

from __future__ import annotations

L_BRACKET = (0.08, 0.03, 0.12)
"""Leg length, leg thickness and height of :func:`l_bracket_obj`'s default L, metres."""


def l_bracket_obj(leg: float = L_BRACKET[0], thick: float = L_BRACKET[1], tall: float = L_BRACKET[2]) -> str:
    """An L-shaped prism as OBJ text: concave, so its convex hull would fill the inner corner."""
    outline = [(0, 0), (leg, 0), (leg, thick), (thick, thick), (thick, leg), (0, leg)]
    n = len(outline)
    lines = [f"v {x} {y} 0" for x, y in outline] + [f"v {x} {y} {tall}" for x, y in outline]
    faces = []
    for k in range(1, n - 1):  # the L is star-shaped from its corner vertex: fan the caps from it
        faces += [(1, k + 2, k + 1), (n + 1, n + k + 1, n + k + 2)]
    for i in range(n):
        j = (i + 1) % n
        faces += [(i + 1, j + 1, n + j + 1), (i + 1, n + j + 1, n + i + 1)]
    return "\n".join(lines + [f"f {a} {b} {c}" for a, b, c in faces]) + "\n"
