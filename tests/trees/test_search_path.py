"""Where includes are found: beside the including file, the search path, and the packaged trees by name."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from frida_bt.trees import load_spec, validate_file
from frida_bt.trees.paths import packaged_dir, packaged_names, tree_file

REPO = Path(__file__).resolve().parents[2]


def problems(path, **kwargs) -> list[str]:
    return [f"{p.mark}: {p.message}" for p in validate_file(path, **kwargs)]


def test_a_nested_include_resolves_beside_the_including_file(write, tmp_path) -> None:
    top = write("tree: top\nroot:\n  include: {tree: lib/mid.yaml}\n", "top.yaml")
    write("tree: mid\nroot:\n  include: {tree: leaf.yaml}\n", "lib/mid.yaml")
    write("tree: leaf\nroot: t_script\n", "lib/leaf.yaml")
    assert problems(top) == []
    spec = load_spec(top)
    mid = spec.root.included
    assert mid.path == str(tmp_path / "lib/mid.yaml")
    assert mid.root.included.path == str(tmp_path / "lib/leaf.yaml")


def test_the_including_files_folder_comes_before_the_search_path(write, tmp_path) -> None:
    top = write("tree: top\nroot:\n  include: {tree: sub/mid.yaml}\n", "top.yaml")
    write("tree: mid\nroot:\n  include: {tree: leaf.yaml}\n", "sub/mid.yaml")
    write("tree: near\nroot: t_script\n", "sub/leaf.yaml")
    write("tree: far\nroot: t_script\n", "other/leaf.yaml")
    spec = load_spec(top, search_path=[tmp_path / "other"])
    assert spec.root.included.root.included.name == "near"


def test_the_search_path_finds_what_is_not_beside_the_file(write, tmp_path) -> None:
    top = write("tree: top\nroot:\n  include: {tree: leaf.yaml}\n", "a/top.yaml")
    write("tree: far\nroot: t_script\n", "lib/leaf.yaml")
    (missing,) = validate_file(top)
    assert f"{missing.mark}: {missing.message}" == f"{top}:3:19: included tree 'leaf.yaml' not found"
    assert missing.hint == f"searched: {tmp_path / 'a'}"
    assert problems(top, search_path=[tmp_path / "lib"]) == []


def test_packaged_trees_are_named_frida_colon_file(write) -> None:
    assert "frida:pick.yaml" in packaged_names() and "frida:cutlery.yaml" in packaged_names()
    assert tree_file("frida:pick.yaml") == packaged_dir() / "pick.yaml"
    top = write("tree: mine\nroot:\n  include: {tree: frida:cutlery.yaml, params: {object: fork}}\n")
    spec = load_spec(top)
    assert spec.root.included.path == "frida:cutlery.yaml"
    # cutlery.yaml's own include resolves beside it, in the packaged folder
    attempt = next(n for n in _walk(spec.root) if n.included is not None and n.included.name == "flat_attempt")
    assert attempt.included.path == "frida:flat_attempt.yaml"
    assert problems(top) == []


def test_a_packaged_tree_loads_by_name_from_anywhere(tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert validate_file("frida:pick.yaml") == []
    assert load_spec("frida:pick.yaml").path == "frida:pick.yaml"


def test_an_unknown_packaged_tree_lists_the_packaged_ones(write) -> None:
    top = write("tree: mine\nroot:\n  include: {tree: frida:pik.yaml}\n")
    (p,) = validate_file(top)
    assert f"{p.mark}: {p.message}" == f"{top}:3:19: included tree 'pik.yaml' not found"
    assert "pick.yaml" in p.hint and p.hint.startswith("packaged trees: ")


def test_a_packaged_name_may_not_leave_the_packaged_folder(write) -> None:
    top = write("tree: mine\nroot:\n  include: {tree: 'frida:../setup.py'}\n")
    (p,) = validate_file(top)
    assert "leaves the tree search path" in p.message


def test_the_repo_trees_folder_is_the_packaged_folder_in_a_checkout() -> None:
    assert packaged_dir() == REPO / "trees"


@pytest.mark.skipif(not (REPO / "setup.py").exists(), reason="needs the source tree")
def test_a_build_puts_the_trees_inside_the_package(tmp_path) -> None:
    """What a wheel (or ``pip install .``) installs: setup.py maps trees/ to frida_bt/tree_files."""
    lib = tmp_path / "lib"
    subprocess.run([sys.executable, "setup.py", "-q", "build_py", "--build-lib", str(lib)], cwd=REPO, check=True,
                   capture_output=True, timeout=120)
    shipped = sorted(p.name for p in (lib / "frida_bt/tree_files").glob("*.yaml"))
    assert shipped == sorted(p.name for p in (REPO / "trees").glob("*.yaml"))
    # the installed copy is what frida:<file> names there, from any working directory
    code = ("from frida_bt.trees.paths import packaged_dir; from frida_bt.trees import validate_file; "
            "print(packaged_dir()); print(validate_file('frida:pick.yaml'))")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env={"PYTHONPATH": str(lib)},
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines() == [str(lib / "frida_bt/tree_files"), "[]"]


def _walk(node):
    yield node
    for c in node.children:
        yield from _walk(c)
