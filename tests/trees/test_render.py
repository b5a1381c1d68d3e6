"""Stable names and deterministic renders in every format."""

from __future__ import annotations

import re
import sys

import pytest

from frida_bt.errors import UsageError
from frida_bt.trees import load_spec, load_tree, render
from frida_bt.trees.spec import walk

render_module = sys.modules["frida_bt.trees.render"]  # the package exports the function under the same name

TREE = """\
tree: demo
params:
  object: {type: str, required: true}
root:
  sequence:
    name: demo
    children:
      - t_probe: {label: $object, attempts: 2}
      - selector:
          memory: false
          children: [t_check, {t_script: {name: "say \\"hi\\"", ticks: [F]}}]
      - guard:
          when: t_check
          child:
            timeout: {seconds: 2.5, child: t_arm}
      - parallel: {policy: one, children: [t_grip, t_script]}
      - t_plan
      - try_each: {candidates: t_cands, item: t_cand, max: 3, budget: 10, child: t_use}
"""

MERMAID = """\
flowchart TD
    demo{{"→ demo"}}
    demo_t_probe["t_probe<br/>label: cup, attempts: 2"]
    demo_selector{{"? selector<br/>reactive"}}
    demo_selector_t_check(["t_check"])
    demo_selector_say__hi_["say #quot;hi#quot;<br/>t_script<br/>ticks: ('F',)"]
    demo_guard{{"⛨ guard"}}
    demo_guard_t_check(["t_check"])
    demo_guard_timeout[/"timeout 2.5 s"/]
    demo_guard_timeout_t_arm["t_arm"]
    demo_parallel{{"⇉ parallel<br/>policy: one"}}
    demo_parallel_t_grip["t_grip"]
    demo_parallel_t_script["t_script"]
    demo_t_plan["t_plan"]
    demo_try_each[/"try_each t_cands (max 3, budget 10 s)"/]
    demo_try_each_t_use["t_use"]
    demo --> demo_t_probe
    demo --> demo_selector
    demo_selector --> demo_selector_t_check
    demo_selector --> demo_selector_say__hi_
    demo --> demo_guard
    demo_guard -->|when| demo_guard_t_check
    demo_guard -->|child| demo_guard_timeout
    demo_guard_timeout --> demo_guard_timeout_t_arm
    demo --> demo_parallel
    demo_parallel --> demo_parallel_t_grip
    demo_parallel --> demo_parallel_t_script
    demo --> demo_t_plan
    demo --> demo_try_each
    demo_try_each --> demo_try_each_t_use
    classDef composite fill:#1e88e5,color:#fff,stroke:#0d47a1
    classDef decorator fill:#eceff1,color:#000,stroke:#607d8b
    classDef action fill:#43a047,color:#fff,stroke:#1b5e20
    classDef condition fill:#fb8c00,color:#fff,stroke:#e65100
    class demo,demo_selector,demo_guard,demo_parallel composite
    class demo_t_probe,demo_selector_say__hi_,demo_guard_timeout_t_arm,demo_parallel_t_grip,demo_parallel_t_script,\
demo_t_plan,demo_try_each_t_use action
    class demo_selector_t_check,demo_guard_t_check condition
    class demo_guard_timeout,demo_try_each decorator
"""


def test_mermaid_render(write) -> None:
    assert render(load_tree(write(TREE), {"object": "cup"}), "mermaid") == MERMAID


@pytest.mark.parametrize("fmt", ["unicode", "ascii", "dot", "mermaid"])
def test_renders_are_identical_across_loads(write, fmt) -> None:
    path = write(TREE)
    first, second = (render(load_tree(path, {"object": "cup"}), fmt) for _ in range(2))
    assert first == second
    assert not re.search(r"[0-9a-f]{8}-[0-9a-f]{4}-", first), "no UUIDs in renders"


def test_text_and_dot_renders_show_the_file_names(write) -> None:
    root = load_tree(write(TREE), {"object": "cup"})
    assert render(root, "unicode").splitlines()[:3] == ["{-} demo", "    --> t_probe", "    [o] selector"]  # [o]: a reactive selector
    assert render(root, "ascii").splitlines()[0] == "{-} demo"  # {-}: a sequence with memory
    dot = render(root, "dot")
    assert dot.startswith("digraph demo {")
    # node ids are paths (a repeated name gets no '*'), labels plain words that every PNG font has
    assert '"demo_try_each" -> "demo_try_each_t_use";' in dot and "say 'hi'" in dot
    assert '"demo_selector" [label="selector: selector"' in dot and "*" not in dot


def test_a_file_renders_with_placeholders_for_required_params(write) -> None:
    mermaid = render(write(TREE), "mermaid")
    assert 'demo_t_probe["t_probe<br/>label: $object, attempts: 2"]' in mermaid


def test_default_names_are_deduplicated_among_siblings(write) -> None:
    spec = load_spec(write("tree: t\nroot:\n  sequence:\n    - t_script\n    - t_script\n"
                           "    - t_script: {name: t_script_2}\n    - retry: {attempts: 1, child: t_script}\n"))
    assert [n.name for n in walk(spec.root)] == ["sequence", "t_script", "t_script_3", "t_script_2", "retry", "t_script"]


@pytest.mark.parametrize("fmt, magic", [("svg", b"<svg"), ("png", b"\x89PNG")])
def test_graphviz_images(write, fmt, magic) -> None:
    if render_module.shutil.which("dot") is None:
        pytest.skip("Graphviz is not installed")
    image = render(load_tree(write(TREE), {"object": "cup"}), fmt)
    assert isinstance(image, bytes) and magic in image[:400]


def test_missing_graphviz_is_a_usage_error_with_a_hint(write, monkeypatch) -> None:
    monkeypatch.setattr(render_module.shutil, "which", lambda name: None)
    with pytest.raises(UsageError, match=r"hint: apt-get install graphviz"):
        render(load_tree(write(TREE), {"object": "cup"}), "png")


def test_unknown_format(write) -> None:
    with pytest.raises(UsageError, match="unknown render format 'gif'; use one of unicode, ascii, dot, mermaid, svg, png"):
        render(load_tree(write(TREE), {"object": "cup"}), "gif")
