"""Typed ports: a leaf reads and writes its ports through their Keys, remapped or not."""

from __future__ import annotations

from typing import Any

import pytest

from frida_bt.blackboard import keys
from frida_bt.blackboard.access import MissingInput
from frida_bt.types import Point


def test_a_read_follows_the_tree_s_wiring_and_returns_the_written_value(kit: Any, values: dict[str, Any]) -> None:
    node = kit.leaf("generate_grasps", wiring={"cluster": "bowl_cluster"})
    kit.put("bowl_cluster", values["cluster"])
    assert node.read(node.CLUSTER) is values["cluster"]
    assert node.CLUSTER.key is keys.CLUSTER  # Port[Cluster]: the type checker's view of the read


def test_a_read_of_an_unwritten_input_names_the_port_and_its_key(kit: Any) -> None:
    node = kit.leaf("generate_grasps")
    with pytest.raises(MissingInput, match="input 'cluster' reads '/frida/test/cluster', which nothing has written"):
        node.read(node.CLUSTER)


def test_a_write_of_the_wrong_type_is_refused_with_the_port_s_type(kit: Any) -> None:
    node = kit.leaf("generate_grasps")
    with pytest.raises(TypeError, match=r"output 'grasps' \(/frida/test/grasps\) takes tuple\[Grasp, \.\.\.\], got Point"):
        node.write(node.GRASPS, Point((0.0, 0.0, 0.0)))  # the wrong type, on purpose
    assert not kit.has("grasps")


@pytest.mark.parametrize("stream_on", [False, True])
def test_reads_are_the_same_with_py_trees_activity_stream_off_or_on(kit: Any, values: dict[str, Any],
                                                                    stream_on: bool) -> None:
    # Off, a read goes straight to py_trees' storage; on (a trace), through the client, which logs it.
    import py_trees

    board = py_trees.blackboard.Blackboard
    was = board.activity_stream
    node = kit.leaf("generate_grasps")
    try:
        if stream_on:
            board.enable_activity_stream(maximum_size=100)
        else:
            board.disable_activity_stream()
        assert not node.ports.has("cluster") and node.ports.current("cluster") is None
        with pytest.raises(MissingInput):
            node.read(node.CLUSTER)
        kit.put("cluster", values["cluster"])
        assert node.ports.has("cluster") and node.read(node.CLUSTER) is values["cluster"]
        assert node.ports.current("cluster") is values["cluster"]
        reads = [] if board.activity_stream is None else [
            i for i in board.activity_stream.data if i.activity_type == py_trees.blackboard.ActivityType.READ.value]
        assert bool(reads) is stream_on and all(i.key == "/frida/test/cluster" for i in reads)
    finally:
        board.activity_stream = was
