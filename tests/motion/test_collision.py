"""Collision checking: the broad-phase pool gives coal's every-pair answer; scene edits; allowed contacts."""

from __future__ import annotations

import numpy as np
import pytest

from frida_bt.constants import NAMED_POSES
from frida_bt.types import CollisionObject, Pose

pytestmark = pytest.mark.sim

DOWN = (1.0, 0.0, 0.0, 0.0)  # grasp frame +z pointing down


def _rich_scene():
    from frida_bt.backends.motion.scene import PlanningScene
    from tests.motion.conftest import table_objects

    scene = PlanningScene()
    scene.add(table_objects() + [CollisionObject("ball", "sphere", Pose((-0.25, -0.3, 0.35)), (0.06,))])
    rng = np.random.default_rng(5)
    scene.octomap.insert(rng.uniform([-0.4, -0.8, 0.0], [0.0, -0.6, 0.3], (3000, 3)), scene.carve_boxes())
    return scene


def test_broad_phase_gives_exactly_coals_answer(robot) -> None:
    from frida_bt.backends.motion.collision import CollisionChecker, interpolate

    scene = _rich_scene()
    fast, exact = CollisionChecker(robot, scene), CollisionChecker(robot, scene, broad_phase=False)
    rng = np.random.default_rng(11)
    qs = np.array([robot.random_configuration(rng) for _ in range(1500)])
    a, b = fast.valid_batch(qs), exact.valid_batch(qs)
    np.testing.assert_array_equal(a, b)
    assert 0.2 < a.mean() < 0.95  # the sample has both free and colliding states
    # The ways that stop early agree with the whole batch: the first invalid state, and an edge's.
    assert fast.first_invalid(qs) == int(np.argmin(b))
    for qa, qb in zip(qs[:40], qs[1:41]):
        edge = interpolate(qa, qb, 0.05, include_start=False)
        assert fast.motion_valid(qa, qb, 0.05) == bool(exact.valid_batch(edge).all())


def test_one_state_is_judged_as_in_a_batch_limits_and_tilt_included(robot) -> None:
    from frida_bt.backends.motion.collision import CollisionChecker
    from frida_bt.backends.motion.tilt import TiltLimit

    checker = CollisionChecker(robot, _rich_scene())
    rng = np.random.default_rng(12)
    qs = np.array([robot.random_configuration(rng) for _ in range(300)])
    qs[::7, 1] = robot.limits.upper[1] + 1e-6  # beyond the limits (by more than their slack)
    qs[3::7, 2] = robot.limits.lower[2] - 1e-6
    for tilt in (None, TiltLimit.from_start(robot, qs[1], np.radians(30.0))):
        with checker.keeping(tilt):
            batch = checker.valid_batch(qs)
            before = checker.checks
            one = np.array([checker.valid(q) for q in qs])
            np.testing.assert_array_equal(one, batch)
            assert checker.checks - before == len(qs)  # one check a state, whatever decided it
            assert 0 < one.sum() < len(qs) and not one[::7].any()


def test_a_batch_longer_than_one_call_finds_its_first_contact_in_a_later_call(robot) -> None:
    from frida_bt.backends.motion.collision import STATES_PER_CALL, CollisionChecker

    checker = CollisionChecker(robot, _rich_scene())
    rng = np.random.default_rng(5)
    qs = np.array([robot.random_configuration(rng) for _ in range(4 * STATES_PER_CALL)])
    free, hit = qs[checker.valid_batch(qs)], qs[~checker.valid_batch(qs)]
    assert len(free) > 2 * STATES_PER_CALL and len(hit) > 0
    batch = np.concatenate([free[:2 * STATES_PER_CALL + 3], hit[:1], free[-5:]])
    assert checker.first_invalid(batch) == 2 * STATES_PER_CALL + 3
    assert checker.first_invalid(free) is None


def test_an_edge_is_judged_on_all_its_states_whatever_the_order(robot, checker) -> None:
    from frida_bt.backends.motion.collision import _bisection_steps, interpolate

    def order(n: int) -> list[int]:  # the states' indices (state i at t = (i + 1) / n) as they are checked
        return (np.rint(_bisection_steps(n) * n).astype(int) - 1).tolist()

    assert order(8) == [7, 3, 1, 5, 0, 2, 4, 6]
    for n in (1, 2, 5, 49, 50, 171):
        assert sorted(order(n)) == list(range(n))
        np.testing.assert_array_equal(np.sort(_bisection_steps(n)), np.arange(1, n + 1) / n)
    up = np.array(NAMED_POSES["table_stare"])
    down = np.array([-np.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0])  # the fingers through the table
    near = up + np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.3])
    assert checker.motion_valid(up, near, 0.02) and checker.motion_valid(near, up, 0.02)
    assert not checker.motion_valid(up, down, 0.02)  # blocked at its end
    assert not checker.motion_valid(down, up, 0.02)  # blocked at its first steps only
    assert checker.path_valid(interpolate(up, near, 0.02), 0.02)


def test_robot_against_table_and_named_pose_are_judged(checker) -> None:
    assert checker.valid(NAMED_POSES["table_stare"])
    # The zero pose turned to face the table points the fingers down through its top
    # (the peer notes' pitfall 7: never drop robot-table pairs that collide at the neutral pose).
    down = np.array([-np.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert not checker.valid(down)
    assert ("left_finger_0", "table") in checker.collisions(down)


def test_allowed_contacts_switch_off_every_pair_of_that_object(robot, scene) -> None:
    from frida_bt.backends.motion.collision import CollisionChecker

    checker = CollisionChecker(robot, scene)
    down = np.array([-np.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0])
    allowing = checker.allowing(("table",))
    assert allowing.valid(down)
    assert all("table" not in pair for pair in allowing.pair_names())
    assert not checker.valid(down)  # the checker of the empty set is not changed by that query
    assert allowing.valid(down) and checker.allowing(["table"]) is allowing  # one checker per set


def test_never_colliding_pairs_are_free_on_a_fresh_sample(robot) -> None:
    import pinocchio as pin

    from frida_bt.backends.motion.collision import NEVER_COLLIDING

    gm = pin.GeometryModel()
    for go in robot.geometry.geometryObjects:
        gm.addGeometryObject(pin.GeometryObject(go.name, go.parentJoint, go.parentFrame, go.placement, go.geometry))
    index = {g.name: i for i, g in enumerate(gm.geometryObjects)}
    for a, b in NEVER_COLLIDING:
        gm.addCollisionPair(pin.CollisionPair(index[a], index[b]))
    gd = pin.GeometryData(gm)
    rng = np.random.default_rng(99)
    for _ in range(2000):
        assert not pin.computeCollisions(robot.model, robot.data, gm, gd, robot.random_configuration(rng), True)


def test_attached_object_moves_with_the_wrist_and_detaches_in_place(robot, scene, rng) -> None:
    from frida_bt.backends.motion.collision import CollisionChecker
    from frida_bt.backends.motion.ik import IKSolver

    checker = CollisionChecker(robot, scene)
    target = Pose((-0.2, -0.6, 0.15), DOWN).matrix()
    q = IKSolver(robot).solve(target, np.array(NAMED_POSES["table_stare"]), rng=rng, valid=checker.valid).q
    assert checker.valid(q)
    # A 20 cm stick held in the fingers, reaching 5 cm below the table top.
    tcp = robot.fk(q)
    stick = CollisionObject("stick", "box", Pose.from_matrix(tcp @ Pose((0.0, 0.0, 0.1)).matrix()), (0.02, 0.02, 0.2))
    scene.add([stick])
    scene.attach("stick", robot.fk_batch(q[None])[0, 5])
    assert "stick" in scene.attached and "stick" not in scene.objects
    assert checker.collisions(q) == [("table", "stick")]  # the hand holding it is not a contact
    assert checker.allowing(("stick",)).valid(q)  # allowed: e.g. lifting it off the table
    lifted = robot.fk(q)
    scene.detach("stick", robot.fk_batch(q[None])[0, 5])
    np.testing.assert_allclose(scene.objects["stick"].pose.matrix(), lifted @ Pose((0.0, 0.0, 0.1)).matrix(),
                               atol=1e-9)


def test_octomap_carves_known_objects_and_clears(robot, scene) -> None:
    from frida_bt.backends.motion.collision import CollisionChecker

    can = scene.objects["can"]
    inside = np.array(can.pose.position) + np.random.default_rng(0).uniform(-0.02, 0.02, (200, 3))
    above_table = np.array([[0.0, -0.35, 0.5]])
    n = scene.octomap.insert(np.vstack([inside, above_table]), scene.carve_boxes())
    assert n == 1  # the can's own points are carved: it exists only as its primitive
    checker = CollisionChecker(robot, scene)
    assert ("link6_0", "octomap") in checker.pair_names()
    scene.octomap.clear()
    assert all("octomap" not in pair for pair in checker.pair_names())


def test_bad_collision_objects_are_refused_with_the_reason() -> None:
    from frida_bt.backends.motion.scene import PlanningScene

    scene = PlanningScene()
    with pytest.raises(ValueError, match="collision object 'x': unknown shape 'cone'; known: box, sphere, cylinder"):
        scene.add([CollisionObject("x", "cone", Pose((0, 0, 0)), (1.0,))])
    with pytest.raises(ValueError, match="a cylinder needs 2 positive dimensions, got \\(0.1,\\)"):
        scene.add([CollisionObject("y", "cylinder", Pose((0, 0, 0)), (0.1,))])


def test_a_coarse_look_checks_every_fourth_state_and_the_full_check_adds_only_the_rest(robot, checker) -> None:
    from frida_bt.backends.motion.collision import _bisection_steps, interpolate

    up = np.array(NAMED_POSES["table_stare"])
    near = up + np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.3])
    n = len(interpolate(up, near, 0.02, include_start=False))  # 15 states
    # The coarse states are the first of the bisection order: the last one and every 4th.
    coarse = sorted(np.round(_bisection_steps(n)[:1 + (n - 1) // 4] * n).astype(int).tolist())
    assert coarse == [j for j in range(1, n + 1) if j % 4 == 0 or j == n]
    before = checker.checks
    assert checker.motion_valid(up, near, 0.02, stride=4)
    assert checker.checks - before == len(coarse)
    assert checker.motion_valid(near, up, 0.02)  # the same edge backwards, at every state
    assert checker.checks - before == n
    assert checker.motion_valid(up, near, 0.02) and checker.motion_valid(up, near, 0.02, stride=4)
    assert checker.checks - before == n  # remembered at every state: nothing more to check
    with pytest.raises(ValueError, match="power of two"):
        checker.motion_valid(up, near, 0.02, stride=3)


def test_a_contact_between_the_coarse_states_is_found_by_the_full_check(robot) -> None:
    from frida_bt.backends.motion.collision import CollisionChecker, interpolate
    from frida_bt.backends.motion.scene import PlanningScene

    # A thin plate across the sweep of the base joint: the hand touches it over 0.37 rad, so at
    # 0.15 rad a state an edge's contacts can all lie between its coarse states (0.6 rad apart).
    across = np.array([-np.pi / 2, 0.2, -1.0, 0.0, 0.8, 0.0])  # the hand 0.49 m out, over x = 0
    x, y, z = robot.fk(across)[:3, 3]
    scene = PlanningScene(padding=0.0)
    scene.add([CollisionObject("plate", "box", Pose((float(x), float(y), float(z))), (0.01, 0.12, 0.12))])
    checker = CollisionChecker(robot, scene)
    q = across - np.array([0.4, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert checker.valid(q) and not checker.valid(across)
    for end in np.linspace(1.0, 2.0, 101):  # an edge whose every contact lies off the coarse states
        qb = q + np.array([end, 0.0, 0.0, 0.0, 0.0, 0.0])
        hit = ~checker.valid_batch(interpolate(q, qb, 0.15, include_start=False))
        on_coarse = [j - 1 for j in range(1, len(hit) + 1) if j % 4 == 0 or j == len(hit)]
        if checker.valid(qb) and hit.any() and not hit[on_coarse].any():
            break
    else:
        pytest.fail("no edge with its contacts between the coarse states")
    assert checker.motion_valid(q, qb, 0.15, stride=4)
    assert not checker.motion_valid(q, qb, 0.15)  # the coarse pass is not taken for a full one
    assert not checker.motion_valid(qb, q, 0.15)
