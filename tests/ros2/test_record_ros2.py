"""--record with --backend ros2: the client records what it sees over real DDS, read back with rerun's reader.

Two processes on loopback (a random domain, hard timeouts, each ended by its pid): ``serve sim`` (the
simulated FRIDA's lower nodes) and ``frida-bt run trees/pick.yaml --backend ros2 --record``.  The
recording must hold what came over the wire: the cluster PickPerceptionService returned, the candidates
GraspDetection returned with the one tried, the arm heard on /joint_states at every control step with its
links posed from it, the executed tool paths, and the tree's status; and none of what the wire does not
carry (camera frames, the objects' ground truth).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytestmark = [pytest.mark.ros, pytest.mark.sim]

pytest.importorskip("rerun")

from frida_bt.recording import STATUS_VALUES, read_recording, value_at  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
PICK = ROOT / "trees" / "pick.yaml"
START_S = 180.0
"""Building the served world and discovering it on a loaded 2-core machine, seconds."""
RUN_S = 420.0
"""The client's pick over DDS on a loaded machine, seconds (the hard timeout is above it)."""


def test_a_ros2_pick_records_the_cluster_grasps_arm_and_paths_it_sees(ros_processes, tmp_path: Path) -> None:
    sim = ros_processes.frida_bt("serve", "sim", "--scene", "default", "--seed", "1", name="serve_sim",
                                 timeout=RUN_S + START_S + 60)
    assert sim.wait_for_output("serve sim: ready", START_S), sim.describe()
    rrd, result_json = tmp_path / "ros2.rrd", tmp_path / "result.json"
    client = ros_processes.frida_bt("run", str(PICK), "object=bottle", "--backend", "ros2", "--record", str(rrd),
                                    "--trace", str(tmp_path / "t.jsonl"), "--json", str(result_json), "-q",
                                    name="client", timeout=RUN_S + 30)
    assert client.wait(RUN_S) == 0, client.describe()
    result = json.loads(result_json.read_text())
    rec = read_recording(rrd)
    # the tree's status over the run, and its end
    assert rec["/tree/pick"][-1][1]["Scalars:scalars"] == [STATUS_VALUES["SUCCESS"]]
    assert rec["/tree/failure_chain"][-1][1]["TextDocument:text"] == ["the run succeeded"]
    # the cluster from PickPerceptionService, around the pose the pick grasped
    pick_at = np.array(result["outputs"]["pick_result"]["pick_pose"]["position"])
    cluster = np.array(rec["/world/perception/cluster"][-1][1]["Points3D:positions"])
    assert len(cluster) > 50 and np.linalg.norm(cluster.mean(axis=0)[:2] - pick_at[:2]) < 0.06
    # GraspDetection's candidates by score, and the one tried succeeded with the score the result reports
    scores = rec["/world/grasping/candidates"][-1][1]["score"]
    assert len(scores) >= 1 and all(0.0 <= s <= 1.0 for s in scores)
    tried = rec["/world/grasping/tried"][-1][1]
    assert tried["outcome"] == ["SUCCESS"]
    assert tried["score"][0] == pytest.approx(result["outputs"]["pick_result"]["grasp_score"], abs=1e-6)
    # the arm heard at (nearly) every control step, its links posed from those joints
    ticks = [json.loads(line)["t"] for line in (tmp_path / "t.jsonl").read_text().splitlines()
             if json.loads(line)["kind"] == "tick"]
    joints = [(t, c["Scalars:scalars"]) for t, c in rec["/world/robot/joints"] if t is not None]
    assert len(joints) >= 0.9 * len(ticks) and all(len(q) == 6 for _, q in joints)
    assert max(np.ptp([q for _, q in joints], axis=0)) > 0.3  # the arm moved, rad
    assert len(rec["/world/robot/link6"]) == len(joints)
    # each executed tool path ends where the tool is by the joints heard then
    from frida_bt.backends.motion.robot_model import RobotModel

    model = RobotModel.load()
    executed = rec["/world/motion/executed"]
    assert len(executed) >= 3  # table_stare, the approach, the grasp, the lift, the return
    for t, strip in executed:
        q = value_at(rec["/world/robot/joints"], t, "Scalars:scalars")
        end = np.array(strip["LineStrips3D:strips"][0][-1])
        assert np.linalg.norm(end - model.fk(q)[:3, 3]) < 0.02, t
    # not on the wire: the planned path, camera frames, the objects' ground truth
    for absent in ("/world/motion/planned", "/world/camera/image/rgb", "/world/objects/bottle"):
        assert absent not in rec, absent
