#!/usr/bin/env python3
"""Print the field table of FRIDA's interfaces at one home2 commit, for tests/ros2/test_interfaces.py.

For every definition in interfaces/frida_interfaces/{msg,srv,action}, this reads FRIDA's own file of the
same name from a clone of RoBorregos/home2 at COMMIT (under frida_interfaces/<area>/<kind>/) and prints
one line per field or constant:

    ManipulationAction.goal task_type int8
    GoToHand.goal hand_offset float32 0.1        (a default value, when the file gives one)
    ManipulationTask.constant PICK int8 0

Types are written as in .msg files, with FRIDA's own types qualified (``frida_interfaces/PickResult``).
Run it again when the pinned commit changes and review the diff:

    python3 tools/ros2_interface_table.py --home2 PATH/TO/home2 --commit SHA > tests/ros2/frida_interfaces_<sha8>.txt
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OURS = ROOT / "interfaces" / "frida_interfaces"
SECTIONS = {"msg": ("fields",), "srv": ("request", "response"), "action": ("goal", "result", "feedback")}
PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
              "int64", "uint64", "string", "wstring"}


def qualify(type_: str, package: str = "frida_interfaces") -> str:
    """Return ``type_`` with a package on message types that have none (``PickResult[]`` -> ``pkg/PickResult[]``)."""
    base = type_.split("[", 1)[0]
    base = base.split("<=", 1)[0] if base.startswith(("string<=", "wstring<=")) else base
    if base in PRIMITIVES or "/" in base:
        return type_
    return f"{package}/{type_}"


def parse_definition(text: str, kind: str) -> list[tuple[str, str, str, str]]:
    """Return (section, name, type, value) per field or constant of a .msg/.srv/.action text.

    ``value`` is the default of a field or the value of a constant ('' when there is none); constants
    have the section 'constant'.
    """
    sections = SECTIONS[kind]
    index = 0
    rows = []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if raw.strip().startswith("---"):
            index += 1
            continue
        if not line:
            continue
        type_, rest = line.split(None, 1)
        if "=" in rest.split(None, 1)[0] or rest.split(None, 1)[-1].startswith("="):
            name, value = (part.strip() for part in rest.split("=", 1))
            rows.append(("constant", name, type_, value))
            continue
        parts = rest.split(None, 1)
        rows.append((sections[index], parts[0], qualify(type_), parts[1].strip() if len(parts) > 1 else ""))
    if index != len(sections) - 1:
        raise ValueError(f"a .{kind} has {len(sections)} sections, this one {index + 1}")
    return rows


def home2_files(repo: Path, commit: str) -> dict[tuple[str, str], str]:
    """Map (kind, file name) to its path under frida_interfaces/ at ``commit``."""
    out = subprocess.run(["git", "-C", str(repo), "ls-tree", "-r", "--name-only", commit, "frida_interfaces"],
                         check=True, capture_output=True, text=True).stdout
    found: dict[tuple[str, str], str] = {}
    for path in out.split():
        parts = path.split("/")
        if len(parts) == 4 and parts[2] in SECTIONS:
            found.setdefault((parts[2], parts[3]), path)
    return found


def table(repo: Path, commit: str) -> list[str]:
    """The table's lines for every definition we ship, read from home2 at ``commit``."""
    paths = home2_files(repo, commit)
    lines = [f"# FRIDA's frida_interfaces at RoBorregos/home2 {commit}: <Type>.<section> <name> <type> [value]",
             "# written by tools/ros2_interface_table.py from home2's own files; the definitions in",
             "# interfaces/frida_interfaces must match it field for field (tests/ros2/test_interfaces.py)."]
    for kind in SECTIONS:
        for ours in sorted((OURS / kind).glob(f"*.{kind}")):
            path = paths.get((kind, ours.name))
            if path is None:
                raise SystemExit(f"{ours.name}: not in home2's frida_interfaces at {commit}")
            text = subprocess.run(["git", "-C", str(repo), "show", f"{commit}:{path}"],
                                  check=True, capture_output=True, text=True).stdout
            for section, name, type_, value in parse_definition(text, kind):
                lines.append(" ".join(filter(None, (f"{ours.stem}.{section}", name, type_, value))))
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--home2", type=Path, required=True, help="a clone of RoBorregos/home2")
    parser.add_argument("--commit", required=True, help="the commit to read")
    args = parser.parse_args(argv)
    sys.stdout.write("\n".join(table(args.home2, args.commit)) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
