"""A team's own objects from files: a URDF and an OBJ mesh load, collide as convex parts, and bad files are
one located error (exit 2)."""

from __future__ import annotations

from pathlib import Path

import pytest

from frida_bt.backends.sim import meshes
from frida_bt.backends.sim.robot import pybullet_data_path
from frida_bt.backends.sim.world import SimConfig, SimWorld
from frida_bt.cli import main
from frida_bt.testing.shapes import L_BRACKET, l_bracket_obj

pytestmark = pytest.mark.sim

LEG, THICK, TALL = L_BRACKET


def blob_urdf() -> str:
    return str(Path(pybullet_data_path()) / "random_urdfs" / "017" / "017.urdf")


@pytest.fixture
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv(meshes.CACHE_ENV, str(tmp_path / "cache"))
    return tmp_path / "cache" / "convex"


def write_scene(tmp_path: Path, objects: str) -> Path:
    (tmp_path / "parts").mkdir(exist_ok=True)
    (tmp_path / "parts" / "bracket.obj").write_text(l_bracket_obj())
    scene = tmp_path / "scene.yaml"
    scene.write_text(f"name: own\nobjects:\n{objects}")
    return scene


def test_a_mesh_and_a_urdf_object_stand_on_the_table_seen_by_their_labels(tmp_path: Path, cache: Path) -> None:
    scene = write_scene(tmp_path, "  - {kind: mesh, path: parts/bracket.obj, label: bracket, mass: 0.2,"
                                  " x: 0.08, y: -0.45, yaw: 0}\n"
                                  f"  - {{kind: urdf, path: {blob_urdf()}, label: blob, x: -0.1, y: -0.42}}\n")
    with SimWorld(SimConfig(scene=scene, seed=0)) as world:
        bracket, blob = world.objects["bracket"], world.objects["blob"]
        assert bracket.spec.dimensions == pytest.approx((LEG, LEG, TALL))
        assert bracket.mass == 0.2 and blob.mass == pytest.approx(0.1)  # the URDF's own mass
        # resting on the table, the body's origin at the centre of the L's box
        assert bracket.bottom_z() == pytest.approx(world.table.top_z, abs=0.005)
        assert bracket.pose().position[:2] == pytest.approx((0.08, -0.45), abs=0.002)
        assert abs(blob.bottom_z() - world.table.top_z) < 0.02
        frame = world.camera.capture()
        assert world.detector.detect(frame, "bracket") is not None
        assert world.detector.detect(frame, "blob") is not None
        verdict = world.oracle(params={"object": "bracket"})
        assert verdict["target"] == "bracket" and verdict["rests_on"] == "table" and verdict["clean"]


def test_the_mesh_collides_as_convex_parts_that_leave_its_inner_corner_free(tmp_path: Path, cache: Path) -> None:
    scene = write_scene(tmp_path, "  - {kind: mesh, path: parts/bracket.obj, label: bracket, x: 0.0, y: -0.45,"
                                  " yaw: 0}\n")
    with SimWorld(SimConfig(scene=scene, seed=0, camera_width=32, camera_height=24)) as world:
        body = world.objects["bracket"].body_id
        assert len(world.p.getCollisionShapeData(body, -1, physicsClientId=world.client)) >= 2
        # A ray straight down into the L's inner corner (box centre + a quarter leg outwards in x and y)
        # meets the table, not the object: the convex hull of the L would have filled it.
        x, y, _ = world.objects["bracket"].pose().position
        corner = (x + LEG / 4, y + LEG / 4)
        hit = world.p.rayTest((*corner, 0.3), (*corner, -0.05), physicsClientId=world.client)[0]
        assert hit[0] == world.table.body_id
        leg = world.p.rayTest((x - LEG / 2 + THICK / 2, y, 0.3), (x - LEG / 2 + THICK / 2, y, -0.05),
                              physicsClientId=world.client)[0]
        assert leg[0] == body and leg[3][2] == pytest.approx(TALL, abs=0.01)


def test_the_decomposition_is_cached_by_the_mesh_bytes(tmp_path: Path, cache: Path,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    mesh = tmp_path / "bracket.obj"
    mesh.write_text(l_bracket_obj())
    first = meshes.decomposition(str(mesh))
    assert first.parent == cache and first.read_text().count("\no ") + first.read_text().startswith("o ") >= 2

    def no_second_run(*_args: object, **_kw: object) -> None:
        raise AssertionError("CoACD ran again for a cached mesh")

    import coacd

    monkeypatch.setattr(coacd, "run_coacd", no_second_run)
    assert meshes.decomposition(str(mesh)) == first
    other = tmp_path / "wider.obj"
    other.write_text(l_bracket_obj(leg=0.1))
    with pytest.raises(AssertionError, match="ran again"):  # other bytes, another key
        meshes.decomposition(str(other))


BAD = {  # the objects list (line 3 of the file), where the problem is, what the message says
    "missing": ("  - {kind: mesh, path: parts/nothing.obj, label: x}\n", "3:24", "no such file"),
    "unreadable": ("  - {kind: mesh, path: parts/garbage.obj, label: x}\n", "3:24", "not an OBJ vertex or face"),
    "no_faces": ("  - {kind: mesh, path: parts/empty.obj, label: x}\n", "3:24", "has no faces"),
    "flat": ("  - {kind: mesh, path: parts/flat.obj, label: x}\n", "3:24", "has zero volume"),
    "too_large": ("  - {kind: mesh, path: parts/bracket.obj, scale: 10, label: x}\n", "3:5",
                  "too large for the table area"),
    "no_path": ("  - {kind: urdf, label: x}\n", "3:5", "a urdf object needs a path"),
    "bad_mass": ("  - {kind: mesh, path: parts/bracket.obj, mass: -1}\n", "3:49", "mass must be positive"),
    "bad_scale": ("  - {kind: mesh, path: parts/bracket.obj, scale: 0}\n", "3:50", "scale must be positive"),
    "library_path": ("  - {kind: can, path: parts/bracket.obj}\n", "3:23", "only an object made from a file"),
    "not_urdf": ("  - {kind: urdf, path: parts/bracket.obj}\n", "3:24", "a urdf object is read from a .urdf file"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_bad_object_file_is_one_located_error(case: str, tmp_path: Path, cache: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    objects, where, message = BAD[case]
    scene = write_scene(tmp_path, objects)
    (tmp_path / "parts" / "garbage.obj").write_bytes(b"v 1 2 3\nf 1 2 x\n")
    (tmp_path / "parts" / "empty.obj").write_text("# nothing\n")
    (tmp_path / "parts" / "flat.obj").write_text("v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0.1 0.1 0\nf 1 2 3\nf 2 4 3\n")
    assert main(["scene", str(scene)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    first = err.splitlines()[0]
    assert first.startswith(f"error: {scene}:{where}: ") and message in first, err
    assert "hint: " in err


TREES = Path(__file__).resolve().parents[2] / "trees"
OWN_OBJECTS = {  # name: its scene entry (the mesh is written by write_scene)
    # blob (31 mm tall) is placed upright too, but the fingers touch the table on the way: placed_ok false
    "bracket": "  - {kind: mesh, path: parts/bracket.obj, label: bracket, mass: 0.2}\n",
    "blob": f"  - {{kind: urdf, path: {Path(pybullet_data_path()) / 'random_urdfs/000/000.urdf'}, label: blob}}\n",
}


@pytest.mark.slow
@pytest.mark.parametrize(("name", "task"), [("blob", "pick"), ("bracket", "pick"), ("bracket", "pick_and_place")])
def test_the_pick_and_place_trees_handle_an_object_from_a_file(name: str, task: str, tmp_path: Path,
                                                               cache: Path) -> None:
    from frida_bt.runtime import run

    scene = write_scene(tmp_path, OWN_OBJECTS[name])
    result = run(TREES / "manipulation.yaml", {"task_type": task, "object": name}, backends="sim",
                 scene=str(scene), seed=0)
    assert result.status == "SUCCESS", result.failure
    oracle = result.oracle
    assert oracle is not None and oracle["target"] == name and oracle["knocked_over"] == []
    if task == "pick":
        assert oracle["lifted"] and oracle["held"] and oracle["placed_ok"] is None
    else:
        assert oracle["placed_ok"] and oracle["placed_on"] == "table" and not oracle["held"]
