"""The hand model's figures against the sim gripper's collision shapes (pybullet ray casts)."""

from __future__ import annotations

import numpy as np
import pytest

from frida_bt.backends.grasping.hand import SIM_HAND

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def gripper():
    """pybullet DIRECT with the xArm6 at q = 0; yields (p, body, to_world) where to_world maps flange coords."""
    import pybullet as p
    import pybullet_data

    client = p.connect(p.DIRECT)
    p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
    body = p.loadURDF("xarm/xarm6_with_gripper.urdf", useFixedBase=True, physicsClientId=client)
    state = p.getLinkState(body, 7, computeForwardKinematics=True, physicsClientId=client)
    origin = np.array(state[4])
    rot = np.array(p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
    yield p, body, client, lambda v: list(origin + rot @ np.asarray(v)), lambda w: (np.asarray(w) - origin) @ rot
    p.disconnect(physicsClientId=client)


def _drive(p, body, client, value: float) -> None:
    for j in range(8, 14):  # drive_joint and its five mimic joints
        p.resetJointState(body, j, value, physicsClientId=client)


def _ray(p, client, body, to_world, to_flange, a, b):
    hit = p.rayTest(to_world(a), to_world(b), physicsClientId=client)[0]
    return (hit[1], to_flange(hit[3])) if hit[0] == body else (None, None)


def test_open_pads_and_grasp_frame_offset(gripper) -> None:
    p, body, client, to_world, to_flange = gripper
    _drive(p, body, client, 0.0)
    off = SIM_HAND.flange_offset
    # Pad inner faces at the pad centre height: the opening.
    link_l, left = _ray(p, client, body, to_world, to_flange, [0, 0, off], [0, 0.12, off])
    link_r, right = _ray(p, client, body, to_world, to_flange, [0, 0, off], [0, -0.12, off])
    assert (link_l, link_r) == (9, 12)
    assert left[1] - right[1] == pytest.approx(SIM_HAND.opening, abs=0.0015)
    # The open pad ends (tip) just beyond tip_open, and it starts at most 5 mm behind the knuckle stop.
    zs = np.arange(off - 0.05, off + 0.04, 0.001)
    on_pad = [z for z in zs if _ray(p, client, body, to_world, to_flange, [0, 0, z], [0, 0.12, z])[0] == 9]
    assert max(on_pad) - off == pytest.approx(SIM_HAND.tip_open, abs=0.002)
    assert SIM_HAND.palm_z - 0.008 <= min(on_pad) - off <= SIM_HAND.palm_z


def test_closed_tips_and_base_front(gripper) -> None:
    p, body, client, to_world, to_flange = gripper
    _drive(p, body, client, 0.85)
    off = SIM_HAND.flange_offset
    zs = np.arange(off, off + 0.05, 0.001)
    on_pad = [z for z in zs if _ray(p, client, body, to_world, to_flange, [0, 0.05, z], [0, 0.0, z])[0] == 9]
    assert max(on_pad) - off == pytest.approx(SIM_HAND.tip_closed, abs=0.002)
    _drive(p, body, client, 0.0)
    link, hit = _ray(p, client, body, to_world, to_flange, [0, 0, 0.25], [0, 0, 0.0])
    assert link == 7 and hit[2] - off == pytest.approx(SIM_HAND.base_front_z, abs=0.002)


def test_knuckles_block_the_gap_behind_the_stop(gripper) -> None:
    p, body, client, to_world, to_flange = gripper
    off = SIM_HAND.flange_offset
    for drive in (0.2, 0.4):
        _drive(p, body, client, drive)
        z_stop = off + SIM_HAND.palm_z - 0.005
        link, hit = _ray(p, client, body, to_world, to_flange, [0, 0, z_stop], [0, 0.12, z_stop])
        pad_link, pad = _ray(p, client, body, to_world, to_flange, [0, 0, off], [0, 0.12, off])
        assert link in (9, 10) and pad_link == 9
        assert hit[1] <= pad[1] + 0.003  # behind the stop, the inner knuckle is as close as the pad
