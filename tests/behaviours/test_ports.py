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
