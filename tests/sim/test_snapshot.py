"""``frida-bt scene NAME --snapshot``: a real PNG of both views and the scene's ground truth as JSON."""

from __future__ import annotations

import json
import struct
import zlib

import numpy as np
import pytest

from frida_bt.backends.sim.snapshot import snapshot_scene, write_png

pytestmark = pytest.mark.sim


def read_png(path) -> np.ndarray:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", data[16:24])
    idat = data[data.index(b"IDAT") + 4:data.index(b"IEND") - 8]
    raw = np.frombuffer(zlib.decompress(idat), np.uint8).reshape(height, 1 + 3 * width)
    assert (raw[:, 0] == 0).all()
    return raw[:, 1:].reshape(height, width, 3)


def test_png_writer_round_trips(tmp_path) -> None:
    image = np.random.default_rng(0).integers(0, 256, (7, 5, 3), dtype=np.uint8)
    write_png(tmp_path / "x.png", image)
    np.testing.assert_array_equal(read_png(tmp_path / "x.png"), image)


def test_snapshot_writes_both_views_and_the_objects(tmp_path) -> None:
    png, js = tmp_path / "scene.png", tmp_path / "scene.json"
    data = snapshot_scene("tableware", 0, str(png), str(js), width=160, height=120)
    image = read_png(png)
    assert image.shape == (120, 160 + 8 + 160, 3)
    camera, third = image[:, :160], image[:, 168:]
    assert camera.std() > 10 and third.std() > 10  # not blank
    assert json.loads(js.read_text()) == data
    assert set(data["objects"]) == {"plate", "bowl", "mug", "cup"}
    assert {v["label"] for v in data["visible"]} == {"plate", "bowl", "mug", "cup"}
    bowl = data["objects"]["bowl"]
    assert bowl["kind"] == "bowl" and bowl["position"][2] == pytest.approx(0.0325, abs=0.002)
    assert data["table"]["top_z"] == 0.0 and data["seed"] == 0 and data["scene"] == "tableware"
