"""Grasp configs: the packaged YAML files and their errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from frida_bt.backends.grasping.config import approach_directions, config_from_dict, load_config
from frida_bt.errors import BackendError


def test_packaged_configs_are_frida_s_three_families() -> None:
    top, frontal, shelf = (load_config(n) for n in ("top", "frontal", "shelf"))
    assert top.direction == (0.0, 0.0, -1.0) and top.max_angle == pytest.approx(0.52)
    assert frontal.direction == "radial" and shelf.direction_down == pytest.approx(-0.25)
    assert shelf.max_angle == pytest.approx(0.95)
    assert top.hand_axes == ("curvature", "normal", "axis") and frontal.hand_axes == ("curvature", "normal")


def test_radial_direction_points_away_from_the_arm_base() -> None:
    shelf = load_config("shelf")
    d = approach_directions(shelf, np.array([[0.0, -0.5, 0.1], [0.3, 0.0, 0.1]]))
    np.testing.assert_allclose(d[0], np.array([0.0, -1.0, -0.25]) / math.hypot(1.0, 0.25))
    np.testing.assert_allclose(d[1], np.array([1.0, 0.0, -0.25]) / math.hypot(1.0, 0.25))


def test_unknown_key_is_an_error_naming_it() -> None:
    with pytest.raises(BackendError, match=r"x.yaml: unknown key 'filters.max_apperture'"):
        config_from_dict("x", {"filters": {"max_apperture": 0.05}}, source="x.yaml")
    with pytest.raises(BackendError, match=r"unknown section 'filter'"):
        config_from_dict("x", {"filter": {}}, source="x.yaml")


def test_weights_override_only_what_is_given() -> None:
    cfg = config_from_dict("x", {"scoring": {"weights": {"reach": 1.0}}})
    assert cfg.weights["reach"] == 1.0 and cfg.weights["antipodal"] == pytest.approx(0.25)
