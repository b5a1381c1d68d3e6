"""A recording shows the scene: read back with rerun's own reader, each entity kind is there with sane values.

The fakes check the tree, perception, grasp and failure-chain parts cheaply; a
short sim run on the pour scene checks the world side (robot posed at every
control step, objects, particles, camera frames); a full sim pick (slow) checks
the geometry: the cluster inside the camera's frustum, the robot following its
joints, the tool paths starting at the robot.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from frida_bt.cli import main
from frida_bt.runtime import run

pytest.importorskip("rerun")

from frida_bt.failure_chain import render_failure_chain  # noqa: E402
from frida_bt.recording import MAX_POINTS, STATUS_VALUES, read_recording, value_at  # noqa: E402
from frida_bt.recording_frame import render_frame  # noqa: E402
from frida_bt.scene_recording import score_colors  # noqa: E402
from frida_bt.trace import Trace  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
PICK = ROOT / "trees" / "pick.yaml"
SMALL = ROOT / "tests" / "cli" / "small.yaml"


def _at(rows: list[tuple[float | None, dict[str, Any]]], t: float, component: str) -> Any:
    """The value of ``component`` in effect at time ``t`` (the latest row at or before it, static rows count)."""
    value = value_at(rows, t, component)
    assert value is not None, f"no {component} at {t}"
    return value


def _png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def _rgba(packed: int) -> tuple[int, int, int]:
    return (packed >> 24) & 255, (packed >> 16) & 255, (packed >> 8) & 255


def _record(tmp_path: Path, tree: Path, params: dict[str, Any], **options: Any) -> tuple[Any, dict, Trace]:
    path = tmp_path / "run.rrd"
    trace = Trace(None, timings=False)
    result = run(tree, params, record=path, trace=trace, **options)
    trace.close()
    return result, read_recording(path), trace


# --------------------------------------------------------------------------- fakes (default run)


def test_fake_pick_records_grasps_by_score_the_one_tried_and_the_cluster(tmp_path: Path) -> None:
    result, rec, trace = _record(tmp_path, PICK, {"object": "bottle"}, backends="fake")
    assert result.status == "SUCCESS"
    _, cand = rec["/world/grasping/candidates"][-1]
    scores = np.array(cand["score"])
    assert len(scores) == len(cand["Arrows3D:origins"]) >= 2
    assert ((scores >= 0) & (scores <= 1)).all()
    assert [_rgba(c) for c in cand["Arrows3D:colors"]] == [tuple(c) for c in score_colors(scores)]
    # the one tried is the best, drawn yellow while it is tried, then with its outcome
    tried = rec["/world/grasping/tried"]
    assert [r[1]["outcome"] for r in tried] == [["trying"], ["SUCCESS"]]
    assert tried[-1][1]["score"] == [pytest.approx(scores.max())]
    assert result.outputs["pick_result"].grasp_score == pytest.approx(scores.max())
    # the cluster's points lie in the object's collision primitive (a box at its pose)
    points = np.array(rec["/world/perception/cluster"][-1][1]["Points3D:positions"])
    centre = np.array(rec["/world/perception/primitives/bottle"][-1][1]["Transform3D:translation"][0])
    half = np.array(rec["/world/perception/primitives/bottle/shape"][-1][1]["Boxes3D:half_sizes"][0])
    assert len(points) > 10
    assert (np.abs(points - centre).max(axis=0) <= half.max() + 1e-3).all()
    # the tree's status and the end
    assert rec["/tree/pick"][-1][1]["Scalars:scalars"] == [STATUS_VALUES["SUCCESS"]]
    assert rec["/tree/failure_chain"][-1][1]["TextDocument:text"] == ["the run succeeded"]


class _HeardJoints:
    """What the ros2 backend's ``motion.joint_states`` offers (the latest /joint_states), here fed by the
    fakes' own joints: a world-less backend whose arm the recording hears."""

    def __init__(self, motion: Any) -> None:
        self.motion = motion

    def arm(self, timeout: float) -> tuple[float, ...]:
        return tuple(self.motion.joints())


def test_a_backend_without_a_world_records_the_arm_it_hears(tmp_path: Path) -> None:
    from frida_bt.backends import make_backends
    from frida_bt.backends.motion.robot_model import RobotModel

    backends = make_backends("fake", seed=0, inject="close=slip,ok")
    backends.motion.joint_states = _HeardJoints(backends.motion)
    result, rec, trace = _record(tmp_path, PICK, {"object": "bottle"}, backends=backends)
    assert result.status == "SUCCESS"
    ticks = [round(r["t"], 6) for r in trace.records if r["kind"] == "tick"]
    joints = [(round(t, 6), c["Scalars:scalars"]) for t, c in rec["/world/robot/joints"] if t is not None]
    assert [t for t, _ in joints] == ticks  # the heard joints at every control step
    assert len({tuple(q) for _, q in joints}) > 1  # the arm moved between them
    import pinocchio as pin

    robot = RobotModel.load()
    link6 = {round(t, 6): c["Transform3D:translation"][0] for t, c in rec["/world/robot/link6"] if t is not None}
    frame = robot.model.getFrameId("link6")
    for t, q in joints:  # each link posed from the joints heard at that step, as pinocchio's own FK has it
        pin.framesForwardKinematics(robot.model, robot.data, np.asarray(q))
        assert np.linalg.norm(np.array(link6[t]) - robot.data.oMf[frame].translation) < 1e-6, t
    assert "/world/camera/image/rgb" not in rec and "/world/objects/bottle" not in rec  # the sim's alone
    assert "/world/grasping/candidates" in rec and "/world/perception/cluster" in rec


def test_a_still_needs_a_recording_with_a_camera_frame(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["frame", str(tmp_path / "none.rrd"), str(tmp_path / "out.png")]) == 2
    assert capsys.readouterr().err.startswith(f"error: {tmp_path / 'none.rrd'}: no such recording")
    _record(tmp_path, SMALL, {"object": "cup"}, backends="fake")  # the fakes have no camera
    assert main(["frame", str(tmp_path / "run.rrd"), str(tmp_path / "out.png")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {tmp_path / 'run.rrd'}: no camera frame in this recording")
    assert not (tmp_path / "out.png").exists()


def test_a_failed_run_records_its_failure_chain_and_a_blueprint(tmp_path: Path) -> None:
    from rerun.chunk import RrdReader

    result, rec, trace = _record(tmp_path, SMALL, {}, backends="fake", inject="detect=miss,miss")
    assert result.status == "FAILURE"
    text = rec["/tree/failure_chain"][-1][1]["TextDocument:text"][0]
    assert text == render_failure_chain(trace.records)
    assert "OBJECT_NOT_FOUND" in text
    assert rec["/tree/small/find"][-1][1]["Scalars:scalars"] == [STATUS_VALUES["FAILURE"]]
    assert len(RrdReader(str(tmp_path / "run.rrd")).blueprints()) == 1


# --------------------------------------------------------------------------- a short sim run (default run)


def test_sim_records_robot_objects_particles_and_camera_every_step(tmp_path: Path) -> None:
    result, rec, trace = _record(tmp_path, SMALL, {"object": "cup"}, backends="sim", scene="pour", seed=1)
    ticks = [r["t"] for r in trace.records if r["kind"] == "tick"]
    joints = rec["/world/robot/joints"]
    # posed at every control step: one joint row and one link transform per tick
    assert [round(t, 6) for t, _ in joints if t is not None][-len(ticks):] == [round(t, 6) for t in ticks]
    assert len(rec["/world/robot/link6"]) >= len(ticks)
    assert all(len(c["Scalars:scalars"]) == 6 for _, c in joints)
    assert rec["/world/robot/link6/mesh"][0][1]["Asset3D:media_type"] == ["model/stl"]
    # the pour particles, each tick, around the cup they start in
    particles = rec["/world/particles"]
    assert len(particles) >= len(ticks)
    cup = np.array(_at(rec["/world/objects/cup"], 0.0, "Transform3D:translation")[0])
    xyz = np.array(particles[0][1]["Points3D:positions"])
    assert len(xyz) == 20 and np.linalg.norm(xyz[:, :2] - cup[:2], axis=1).max() < 0.06
    # a camera frame per perception call, RGB and depth of the camera's size
    perception_calls = [c for r in trace.records for c in r.get("calls", [])
                        if c["backend"] == "perception" and "args" in c]
    rgb = rec["/world/camera/image/rgb"]
    assert len(rgb) == len(perception_calls) >= 1
    fmt = rgb[0][1]["Image:format"][0]
    assert (fmt["width"], fmt["height"]) == (640, 480)
    depth = rec["/world/camera/image/depth"][0][1]
    assert depth["DepthImage:meter"] == [1000.0]
    # the cloud it saw, in the camera's colours, thinned to at most MAX_POINTS
    cloud = rec["/world/perception/cloud"][0][1]
    assert 1000 < len(cloud["Points3D:positions"]) == len(cloud["Points3D:colors"]) <= MAX_POINTS
    assert len(set(cloud["Points3D:colors"])) > 10
    assert result.oracle is not None
    # a still of it: the camera frame as a PNG of the camera's size, by the command the README gives
    assert main(["frame", str(tmp_path / "run.rrd"), str(tmp_path / "frame.png")]) == 0
    assert _png_size(tmp_path / "frame.png") == (640, 480)
    assert main(["frame", str(tmp_path / "run.rrd"), str(tmp_path / "early.png"), "--at", "-1"]) == 2


# --------------------------------------------------------------------------- a full sim pick (slow)


def _pinhole(rec: dict, t: float) -> tuple[np.ndarray, tuple[int, int]]:
    m = np.array(_at(rec["/world/camera/image"], t, "Pinhole:image_from_camera")[0]).reshape(3, 3).T
    w, h = _at(rec["/world/camera/image"], t, "Pinhole:resolution")[0]
    return m, (int(w), int(h))


def _pose(rec: dict, entity: str, t: float) -> np.ndarray:
    from frida_bt.types import Pose

    xyz = _at(rec[entity], t, "Transform3D:translation")[0]
    q = _at(rec[entity], t, "Transform3D:quaternion")[0]
    return Pose(tuple(xyz), tuple(q)).matrix()


@pytest.mark.slow
def test_sim_pick_recording_geometry(tmp_path: Path) -> None:
    from frida_bt.backends.sim.bundle import robot_model
    from frida_bt.constants import LINK_EEF

    result, rec, trace = _record(tmp_path, PICK, {"object": "bottle"}, backends="sim", seed=0)
    assert result.status == "SUCCESS"
    for kind in ("camera/image/rgb", "camera/image/depth", "perception/cloud", "perception/scene",
                 "perception/cluster", "perception/primitives/bottle/shape", "grasping/candidates",
                 "grasping/tried", "motion/planned", "motion/executed", "robot/joints", "objects/bottle"):
        assert f"/world/{kind}" in rec, kind
    # the cluster lies inside the camera's frustum at the time it was clustered
    t_cluster, cluster = rec["/world/perception/cluster"][-1]
    points = np.array(cluster["Points3D:positions"])
    camera = _pose(rec, "/world/camera", t_cluster)
    k, (w, h) = _pinhole(rec, t_cluster)
    local = (np.linalg.inv(camera) @ np.column_stack([points, np.ones(len(points))]).T)[:3]
    assert (local[2] > 0.1).all()
    uv = (k @ local)[:2] / local[2]
    assert ((uv[0] >= 0) & (uv[0] <= w) & (uv[1] >= 0) & (uv[1] <= h)).all()
    # the robot's link poses follow its joints: pybullet's links against pinocchio's FK of the logged joints
    model = robot_model()
    rows = [(t, c["Scalars:scalars"]) for t, c in rec["/world/robot/joints"] if t is not None]
    for t, q in rows[:: max(1, len(rows) // 25)]:
        eef = _pose(rec, f"/world/robot/{LINK_EEF}", t)
        assert np.linalg.norm(eef[:3, 3] - model.fk(q, "link_eef")[:3, 3]) < 2e-3, t
    # grasp scores in [0, 1]; the one tried succeeded, and the bottle went up with it
    for _, cand in rec["/world/grasping/candidates"]:
        assert all(0.0 <= s <= 1.0 for s in cand["score"])
    assert rec["/world/grasping/tried"][-1][1]["outcome"] == ["SUCCESS"]
    bottle = rec["/world/objects/bottle"]
    z0 = _at(bottle, 0.0, "Transform3D:translation")[0][2]
    assert bottle[-1][1]["Transform3D:translation"][0][2] > z0 + 0.1
    # each planned tool path starts at the tool where it was planned; the executed one ends where the tool is
    for t, planned in rec["/world/motion/planned"]:
        q = _at(rec["/world/robot/joints"], t, "Scalars:scalars")
        start = np.array(planned["LineStrips3D:strips"][0][0])
        assert np.linalg.norm(start - model.fk(q)[:3, 3]) < 0.02, t
    for t, executed in rec["/world/motion/executed"]:
        q = _at(rec["/world/robot/joints"], t, "Scalars:scalars")
        end = np.array(executed["LineStrips3D:strips"][0][-1])
        assert np.linalg.norm(end - model.fk(q)[:3, 3]) < 0.02, t
    # the still at the grasp search: the cluster drawn in cyan where it projects, the tried grasp's outcome
    drawn = render_frame(tmp_path / "run.rrd", tmp_path / "frame.png")
    assert drawn["t"] == rec["/world/grasping/candidates"][-1][0]
    assert drawn["cluster_points"] == len(points) and drawn["tried"] == "SUCCESS"
    assert _png_size(tmp_path / "frame.png") == (w, h)


def test_heatmap_points_carry_the_scores_the_best_place_point_comes_from() -> None:
    from frida_bt.backends.perception.heatmap import HeatmapPlacing, place_points
    from frida_bt.scene_recording import heatmap_points
    from frida_bt.types import PlaceRequest, PlaneCloud

    g = np.linspace(-0.25, 0.25, 60)
    x, y = np.meshgrid(g + 0.0, g - 0.5)
    surface = np.column_stack([x.ravel(), y.ravel(), np.full(x.size, 0.02)])
    obstacle = np.array([[0.05 + dx, -0.5 + dy, 0.05] for dx in (-0.01, 0, 0.01) for dy in (-0.01, 0, 0.01)])
    plane = PlaneCloud(points=surface, plane=(0.0, 0.0, 1.0, -0.02), height=0.02, obstacles=obstacle)
    placing, request = HeatmapPlacing(), PlaceRequest()
    xyz, scores = heatmap_points(placing, plane, request)
    assert scores.max() == 1.0 and (scores > 0).all()
    assert np.allclose(xyz[:, 2], 0.02)
    best = place_points(plane, request, placing.config, 1)[0]
    assert np.allclose(xyz[np.argmax(scores)], best.xyz)
    # no cell next to the obstacle scores
    assert np.linalg.norm(xyz[:, :2] - [0.05, -0.5], axis=1).min() > request.object_radius
    assert heatmap_points(object(), plane, request) is None
