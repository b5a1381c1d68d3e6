"""Built trees ticked step by step: statuses per tick, recorded failures, blackboard effects."""

from __future__ import annotations

import re
from pathlib import Path

import py_trees
import pytest
from py_trees.common import Status

from frida_bt.clock import SimClock
from frida_bt.errors import TreeConfigError, UsageError
from frida_bt.trees import load_tree, parse_cli_params
from frida_bt.trees.build import load_spec
from frida_bt.types import Code, FailureKind, Point

S, F, R = Status.SUCCESS, Status.FAILURE, Status.RUNNING


def find(root: py_trees.behaviour.Behaviour, name: str) -> py_trees.behaviour.Behaviour:
    """Return the node called ``name`` under ``root``."""
    return next(node for node in root.iterate() if node.name == name)


def run(root, ticks: int, *, clock: SimClock | None = None, dt: float = 0.0) -> list[Status]:
    """Set the tree up with ``clock`` and tick it; advance the clock by ``dt`` after each tick."""
    tree = py_trees.trees.BehaviourTree(root)
    tree.setup(clock=clock)
    out = []
    for _ in range(ticks):
        tree.tick()
        out.append(root.status)
        if clock is not None:
            clock.advance(dt)
    return out


def test_timeout_fails_on_the_sim_clock_and_stops_the_child(write) -> None:
    root = load_tree(write("tree: t\nroot:\n  timeout:\n    seconds: 1.0\n    child: {t_script: {eventually: R}}\n"))
    clock = SimClock()
    # t = 0.0, 0.4, 0.8 running; at 1.2 the deadline (1.0) has passed: fail without ticking the child.
    assert run(root, 4, clock=clock, dt=0.4) == [R, R, R, F]
    failure = root.last_failure()
    assert (failure.kind, failure.code, failure.node) == (FailureKind.TIMEOUT, Code.TIMEOUT, "timeout")
    assert failure.message == "'t_script' still running after 1 s"
    assert find(root, "t_script").log == ["init", "term:INVALID"]


def test_timeout_passes_a_result_in_time(write) -> None:
    root = load_tree(write("tree: t\nroot:\n  timeout: {seconds: 1.0, child: {t_script: {ticks: [R, S]}}}\n"))
    assert run(root, 2, clock=SimClock(), dt=0.4) == [R, S]
    assert root.last_failure() is None


TRY_EACH = """\
tree: t
root:
  sequence:
    name: s
    children:
      - t_probe: {{label: x}}
      - t_plan
      - try_each:
          candidates: t_cands
          item: t_cand
{extra}          child: {{t_use: {{{use}}}}}
"""


def try_each_tree(write, use: str, extra: str = ""):
    return load_tree(write(TRY_EACH.format(use=use, extra=extra)))


def test_try_each_walks_candidates_until_one_succeeds(write) -> None:
    root = try_each_tree(write, "ticks: [F, F, S]")
    # tick 1: candidate 0 fails -> offer 1; tick 2: 1 fails -> offer 2; tick 3: 2 succeeds.
    assert run(root, 3) == [R, R, S]
    use = find(root, "t_use")
    assert use.seen == [0.0, 1.0, 2.0]
    assert py_trees.blackboard.Blackboard.get(root.key("t_cand")) == Point((2.0, 0.0, 0.0))


def test_try_each_stops_at_max_with_the_exhausted_code(write) -> None:
    root = try_each_tree(write, "eventually: F", "          max: 2\n")
    assert run(root, 2) == [R, F]
    failure = root.last_failure()
    assert (failure.kind, failure.code, failure.node) == (FailureKind.EXECUTION, Code.CANDIDATES_EXHAUSTED, "s/try_each")
    assert failure.message == "2 of 4 candidates failed; last: INJECTED: t_use scripted failure"


def test_try_each_stops_at_the_end_of_the_list_with_a_custom_code(write) -> None:
    root = try_each_tree(write, "eventually: F", "          exhausted_code: NO_GRASP\n")
    assert run(root, 4) == [R, R, R, F]
    assert root.last_failure().code == "NO_GRASP"
    assert find(root, "t_use").seen == [0.0, 1.0, 2.0, 3.0]


def test_try_each_budget_on_the_sim_clock(write) -> None:
    root = try_each_tree(write, "eventually: R", "          budget: 1.0\n")
    clock = SimClock()
    assert run(root, 3, clock=clock, dt=0.5) == [R, R, F]
    failure = root.last_failure()
    assert (failure.kind, failure.code) == (FailureKind.TIMEOUT, Code.TIMEOUT)
    assert failure.message == "budget of 1 s spent after 1 of 4 candidates"
    assert find(root, "t_use").log == ["init", "term:INVALID"]


def test_try_each_budget_between_failed_candidates(write) -> None:
    root = try_each_tree(write, "eventually: F", "          budget: 0.9\n")
    assert run(root, 3, clock=SimClock(), dt=0.5) == [R, R, F]
    assert root.last_failure().message == "budget of 0.9 s spent after 2 of 4 candidates"


def test_retry_runs_the_child_at_most_attempts_times(write) -> None:
    root = load_tree(write("tree: t\nroot:\n  retry: {attempts: 3, child: {t_script: {eventually: F}}}\n"))
    assert run(root, 3) == [R, R, F]
    assert find(root, "t_script").log.count("init") == 3


def test_retry_stops_at_the_first_success(write) -> None:
    root = load_tree(write("tree: t\nroot:\n  retry: {attempts: 3, child: {t_script: {ticks: [F, S]}}}\n"))
    assert run(root, 2) == [R, S]


def test_repeat_runs_to_success_count_times(write) -> None:
    root = load_tree(write("tree: t\nroot:\n  repeat: {count: 3, child: t_script}\n"))
    assert run(root, 3) == [R, R, S]


def test_guard_stops_the_child_when_its_condition_fails(write) -> None:
    root = load_tree(write("tree: t\nroot:\n  guard:\n    when: {t_script: {name: ok, ticks: [S, S, F]}}\n"
                           "    child: {t_script: {name: work, eventually: R}}\n"))
    assert run(root, 3) == [R, R, F]
    assert find(root, "work").log == ["init", "term:INVALID"]
    assert root.last_failure().node == "guard/ok"  # the condition's own failure is kept


def test_guard_records_a_failure_when_its_condition_records_none(write) -> None:
    root = load_tree(write("tree: t\nroot:\n  guard:\n    when: {invert: {child: t_script}}\n    child: t_script\n"))
    assert run(root, 1) == [F]
    failure = root.last_failure()
    assert (failure.code, failure.node, failure.message) == (Code.GUARD_FAILED, "guard", "guard condition 'invert' failed")
    assert root.decorated.child.log == []


def test_invert_and_force(write) -> None:
    text = "tree: t\nroot:\n  {op}: {{child: {{t_script: {{eventually: {st}}}}}}}\n"
    cases = {("invert", "S"): F, ("invert", "F"): S, ("force_success", "F"): S, ("force_success", "R"): R,
             ("force_failure", "S"): F, ("force_failure", "F"): F}
    for (op, st), expected in cases.items():
        assert run(load_tree(write(text.format(op=op, st=st), f"{op}{st}.yaml")), 1) == [expected], (op, st)


def test_parallel_policies(write) -> None:
    text = "tree: t\nroot:\n  parallel:\n    policy: {p}\n    children: [{{t_script: {{ticks: [R, S]}}}}, {{t_script: {{eventually: R}}}}]\n"
    assert run(load_tree(write(text.format(p="one"), "one.yaml")), 2) == [R, S]
    assert run(load_tree(write(text.format(p="all"), "all.yaml")), 3) == [R, R, R]


def test_failure_paths_start_at_the_file_root(write) -> None:
    root = load_tree(write("tree: t\nroot:\n  sequence:\n    name: s\n    children: [t_script, {t_script: {eventually: F}}]\n"))
    assert run(root, 1) == [F]
    assert root.last_failure().node == "s/t_script_2"


def test_include_binds_params_and_remaps_keys(write) -> None:
    write("tree: sub\nparams:\n  object: {type: str, required: true}\n"
          "root: {t_probe: {label: $object, attempts: 2}}\n", "sub.yaml")
    root = load_tree(write("tree: t\nparams:\n  thing: {type: str, default: cup}\noutputs: [probed]\nroot:\n"
                           "  sequence:\n    - include: {tree: sub.yaml, params: {object: $thing}, remap: {t_target: probed}}\n"
                           "    - t_plan: {inputs: {target: probed}}\n"))
    assert run(root, 1) == [S]
    assert find(root, "sub").params.label == "cup"  # an include is named after the tree it includes
    assert root.outputs() == {"probed": Point((0.1, 0.2, 0.3))}
    assert not py_trees.blackboard.Blackboard.exists(root.key("t_target"))


def test_each_load_gets_its_own_namespace(write) -> None:
    path = write("tree: t\noutputs: [t_target]\nroot: {t_probe: {label: x}}\n")
    a, b = load_tree(path), load_tree(path)
    assert re.fullmatch(r"/frida/t_\d+", a.namespace) and a.namespace != b.namespace
    run(a, 1)
    assert a.outputs() == {"t_target": Point((0.1, 0.2, 0.3))} and b.outputs() == {}
    assert load_tree(path, namespace="/frida/mine").namespace == "/frida/mine"


def test_inputs_outputs_and_missing_input(write) -> None:
    root = load_tree(write("tree: t\ninputs: [t_target]\noutputs: [t_cands]\nroot: t_plan\n"))
    assert run(root, 1) == [F]
    failure = root.last_failure()
    assert (failure.kind, failure.code) == (FailureKind.PRECONDITION, Code.MISSING_INPUT)
    assert failure.message == "tree 't' needs input(s) t_target; use set_inputs()"
    with pytest.raises(UsageError, match="has no input 'other'"):
        root.set_inputs({"other": 1})
    with pytest.raises(UsageError, match="takes Point, got str"):
        root.set_inputs({"t_target": "here"})
    root.set_inputs({"t_target": Point((0.0, 0.0, 0.0))})
    assert run(root, 1) == [S]
    assert root.last_failure() is None  # a new run starts with last_failure unset
    assert len(root.outputs()["t_cands"]) == 4


def test_required_param_missing_and_unknown_param_at_load(write) -> None:
    path = write("tree: t\nparams:\n  object: {type: str, required: true}\n  n: {type: int, default: 1}\n"
                 "root: {t_probe: {label: $object, attempts: $n}}\n")
    with pytest.raises(TreeConfigError) as info:
        load_tree(path, {"n": 2.5, "objet": "x"})
    # Sorted by place: params given from Python belong to the file (line 0), a mistyped one to its header line.
    assert [f"{p.mark}: {p.message}" for p in info.value.problems] == [
        f"{path}: unknown param 'objet' (did you mean 'object'?)",
        f"{path}: required param 'object' has no value",
        f"{path}:4:3: param 'n': expected int, got float 2.5",
    ]
    assert info.value.problems[0].hint == "params of 't': object: str (required), n: int = 1"
    assert find(load_tree(path, {"object": "cup", "n": 3}), "t_probe").params.attempts == 3


def test_parse_cli_params_types(write) -> None:
    spec = load_spec(write("tree: t\nparams:\n  b: {type: bool, default: false}\n  f: {type: float, default: 1}\n"
                           "  names: {type: 'list[str]', default: []}\n  xs: {type: 'list[float]', default: [0]}\n"
                           "  n: {type: int, default: 1, min: 0}\nroot: t_script\n"))
    assert parse_cli_params(spec, ["b=yes", "f=2", "names=a, b", "xs=[1, 2.5]", "n=3"]) == {
        "b": True, "f": 2.0, "names": ("a", "b"), "xs": (1.0, 2.5), "n": 3}
    assert parse_cli_params(spec, ["b=0", "names=[fork, knife]"]) == {"b": False, "names": ("fork", "knife")}
    with pytest.raises(TreeConfigError) as info:
        parse_cli_params(spec, ["n=-1", "b=maybe", "nams=x", "oops"])
    assert [p.message for p in info.value.problems] == [
        "param 'n': -1 is below the minimum 0",
        "param 'b': expected bool (true/false/1/0/yes/no), got 'maybe'",
        "unknown param 'nams' (did you mean 'names'?)",
        "expected k=v, got 'oops'",
    ]
    assert info.value.problems[0].hint == ("params of 't': b: bool = False, f: float = 1.0, names: list[str] = (), "
                                           "xs: list[float] = (0.0,), n: int = 1")


def test_includes_resolve_in_extra_search_dirs_first_match_wins(write, tmp_path) -> None:
    write("tree: lib\nroot: {t_script: {name: from_lib}}\n", "lib/common.yaml")
    path = write("tree: t\nroot:\n  include: {tree: common.yaml}\n", "main/t.yaml")
    root = load_tree(path, search_path=[tmp_path / "lib"])
    # the included root takes the include's name: by default the included tree's name
    assert root.decorated.name == "lib" and type(root.decorated).__name__ == "Scripted"
    write("tree: local\nroot: t_script\n", "main/common.yaml")
    assert load_tree(path, search_path=[tmp_path / "lib"]).decorated.name == "local"


def test_a_loaded_tree_embeds_in_a_host_tree(write) -> None:
    root = load_tree(write("tree: t\nroot: {sequence: {name: s, children: [t_script, {t_script: {ticks: [R], eventually: F}}]}}\n"))
    host = py_trees.composites.Sequence("host", memory=True, children=[py_trees.behaviours.Success("before"), root])
    assert run(host, 2) == [R, F]
    assert root.last_failure().node == "s/t_script_2"  # paths start at the file's root, not the host's


def test_render_tree_tool(write, tmp_path, capsys) -> None:
    import importlib.util

    spec = importlib.util.spec_from_file_location("render_tree", Path(__file__).parents[2] / "tools" / "render_tree.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    path = write("tree: t\nparams:\n  o: {type: str, required: true}\nroot: {t_probe: {label: $o}}\n")
    assert tool.main([str(path), "--format", "mermaid"]) == 0
    assert 't_probe["t_probe<br/>label: $o"]' in capsys.readouterr().out
    assert tool.main([str(path), "o=cup", "-f", "ascii", "-o", str(tmp_path / "out.txt")]) == 0
    assert (tmp_path / "out.txt").read_text() == "--> t_probe\n"
    assert tool.main([str(path), "x=1"]) == 2
    assert "unknown param 'x'" in capsys.readouterr().err


def test_try_each_with_candidates_of_the_wrong_type_fails_without_raising(write) -> None:
    root = load_tree(write("tree: t\ninputs: [given]\nroot:\n  try_each: {candidates: given, item: t_cand, child: t_use}\n"))
    root.set_inputs({"given": ("not a point",)})
    assert run(root, 1) == [F]
    failure = root.last_failure()
    assert (failure.kind, failure.code, failure.node) == (FailureKind.PRECONDITION, Code.MISSING_INPUT, "try_each")
    assert "takes Point, got str" in failure.message


def test_preempted_frida_decorators_stop_their_child_and_restart_clean(write) -> None:
    # A reactive selector: once 'gate' succeeds (tick 2) the running timeout/try_each branch is preempted.
    root = load_tree(write(
        "tree: t\nroot:\n  selector:\n    memory: false\n    children:\n"
        "      - t_script: {name: gate, ticks: [F, S, F], eventually: F}\n"
        "      - sequence:\n          - t_probe: {label: x}\n          - t_plan\n"
        "          - timeout:\n              seconds: 10\n              child:\n"
        "                try_each: {candidates: t_cands, item: t_cand, child: {t_use: {eventually: R}}}\n"))
    use = find(root, "t_use")
    assert run(root, 3, clock=SimClock(), dt=1.0) == [R, S, R]
    assert use.log == ["init", "term:INVALID", "init"]  # stopped when preempted, started afresh after
    assert use.seen == [0.0, 0.0]  # the restarted try_each offers the first candidate again
