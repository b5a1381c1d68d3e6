"""Fixtures for perception tests: ZED-like intrinsics and a scene-to-cloud helper."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from frida_bt.backends.perception import cloud
from frida_bt.backends.perception import synthetic as syn
from frida_bt.types import CameraIntrinsics, Pose


@pytest.fixture
def small() -> CameraIntrinsics:
    """640x360 ZED-like intrinsics: fast enough for many scenes per test."""
    return syn.zed_intrinsics(640, 360)


@pytest.fixture
def render_cloud() -> Callable[..., tuple[np.ndarray, np.ndarray]]:
    """Render a scene and return (points (N, 3), labels (N,)) of its valid pixels."""

    def _render(scene: syn.Scene, camera: Pose, intrinsics: CameraIntrinsics, rng: np.random.Generator,
                noise: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        depth, labels = syn.render(scene, camera, intrinsics, rng, noise=noise)
        ok = np.isfinite(depth)
        return cloud.deproject(depth, intrinsics, camera, max_depth=10.0), labels[ok]

    return _render
