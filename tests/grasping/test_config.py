"""Grasp configs: the packaged YAML files and their errors."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from frida_bt.backends.grasping import contacts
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


def test_the_low_config_is_the_top_config_with_shorter_contact_patches_and_a_closer_table() -> None:
    top, low = load_config("top"), load_config("low")
    changed = {f.name for f in dataclasses.fields(top) if getattr(top, f.name) != getattr(low, f.name)}
    assert changed == {"name", "min_patch", "table_clearance"}
    assert low.min_patch < top.min_patch and low.table_clearance < top.table_clearance


def test_a_config_that_extends_another_keeps_its_other_keys_and_sections(tmp_path) -> None:
    (tmp_path / "base.yaml").write_text("filters: {min_patch: 0.02, max_aperture: 0.07}\nsampling: {num_samples: 9}\n")
    (tmp_path / "variant.yaml").write_text("extends: base\nfilters: {min_patch: 0.01}\n")
    variant = load_config("variant", tmp_path)
    assert (variant.min_patch, variant.max_aperture, variant.num_samples) == (0.01, 0.07, 9)


@pytest.mark.parametrize(("text", "why"), [("extends: nowhere\n", "variant.yaml: extends unknown config 'nowhere'"),
                                           ("extends: variant\n", "variant.yaml: extends itself")])
def test_a_config_extending_a_missing_config_or_itself_is_an_error(tmp_path, text: str, why: str) -> None:
    (tmp_path / "variant.yaml").write_text(text)
    with pytest.raises(BackendError, match=why):
        load_config("variant", tmp_path)


def _wall_patch(height: float) -> contacts.Entries:
    """A closing region across a slab's raised part: a 20 mm wall on the left, one ``height`` tall on the right."""
    x, z = np.meshgrid(np.linspace(-0.012, 0.012, 5), np.linspace(-0.02, 0.0, 9))
    left = {"x": x.ravel(), "z": z.ravel(), "y": np.full(x.size, -0.03), "n_y": np.full(x.size, -1.0)}
    x, z = np.meshgrid(np.linspace(-0.012, 0.012, 5), np.linspace(-0.02, -0.02 + height, 5))
    right = {"x": x.ravel(), "z": z.ravel(), "y": np.full(x.size, 0.03), "n_y": np.full(x.size, 1.0)}
    cols = {k: np.concatenate([left[k], right[k]]) for k in ("x", "y", "z", "n_y")}
    return contacts.Entries(row=np.zeros(len(cols["x"]), dtype=np.int64), n_up=np.zeros(len(cols["x"])), rows=1,
                            **cols)


def test_a_low_slab_s_short_wall_holds_under_the_low_config_but_not_the_top_one() -> None:
    top, low = load_config("top"), load_config("low")
    down = np.array([[0.0, 0.0, -1.0]])  # a top-down hand: the table's up is against the approach

    def holds(cfg, height: float) -> bool:  # noqa: ANN001
        return bool(contacts.evaluate(_wall_patch(height), np.array([0.06]), down, True, cfg).enough[0])

    between = (low.min_patch + top.min_patch) / 2  # a 30 mm slab's step: 8-15 mm of wall down the pads
    assert not holds(top, between) and holds(low, between)
    assert holds(top, top.min_patch + 0.002) and holds(low, top.min_patch + 0.002)
    assert not holds(low, low.min_patch - 0.002)  # a rim's top edge is still a pivot
