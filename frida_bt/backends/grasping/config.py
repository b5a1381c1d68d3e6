"""Grasp-search configs: what ``configs/<name>.yaml`` holds and how it is read.

One config per approach family, as FRIDA's GPD cfg files (top-down,
frontal, shelf).  Every key has a default here; a YAML file overrides a subset,
grouped in sections ``approach``, ``sampling``, ``filters`` and ``scoring``.
Unknown keys are errors (a typo must not silently fall back to a default).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from frida_bt.errors import BackendError
from frida_bt.types import Code, FailureKind

CONFIG_DIR = Path(__file__).parent / "configs"


@dataclass(frozen=True)
class GraspConfig:
    """Parameters of one grasp search (metres, radians)."""

    name: str = "top"
    # approach
    direction: tuple[float, float, float] | str = (0.0, 0.0, -1.0)
    """Preferred approach: a link_base vector, or 'radial' (horizontal, from the arm
    base to the object) optionally tilted by ``direction_down``."""
    direction_down: float = 0.0
    """With 'radial': z component added before normalising (FRIDA's shelf: -0.25)."""
    max_angle: float = 0.52
    """Reject approaches farther than this from ``direction`` (FRIDA: 0.52 rad top-down)."""
    # sampling
    voxel_size: float = 0.004
    normal_radius: float = 0.012
    nn_radius: float = 0.015
    num_samples: int = 250
    """Sample points per round."""
    min_valid: int = 20
    """Draw another round of samples while fewer grasps than this are valid."""
    sample_rounds: int = 3
    """At most this many rounds of ``num_samples`` (each from points not sampled before)."""
    sample_above_plane: float = 0.006
    hand_axes: tuple[str, ...] = ("curvature", "normal")
    """Rotate the hand about the curvature axis (GPD's hand_axes 2) and/or about the normal, and/or
    approach along the curvature axis (``axis``: top-down across an upright cylinder's body)."""
    num_orientations: int = 8
    num_finger_placements: int = 10
    scene_margin: float = 0.15
    """Scene points farther than this from the object's bounding box are ignored."""
    # filters
    min_aperture: float = 0.004
    max_aperture: float = 0.078
    """Widest object across the pads; the open hand is 0.087 m, leaving room to approach."""
    depth_margin: float = 0.004
    """Stand-off kept from the knuckle stop, the finger tips' obstacles and the base."""
    min_bite: float = 0.008
    """At least this much of the object (along the approach) must lie between the pads."""
    friction_cone: float = 0.60
    """Half-angle of the friction cone, rad.  GPD labels with 20 deg on full multi-view
    clouds; a single view shows the contact sides at grazing angles with tilted
    normals, and the sim's pads and objects have mu = 1 (a 45 deg cone)."""
    min_contacts: int = 4
    contact_band: float = 0.005
    """Points within this of the extreme along the closing axis count as contacts."""
    min_patch: float = 0.015
    """Each side's contacts with a normal in the friction cone span at least this along the pads' most
    vertical direction, metres (a third of the 45 mm pads): a patch on a rim's edge is a pivot, not a grip."""
    one_sided: bool = True
    """Accept a far side seen only as an edge (single views hide one face); see contacts.py."""
    edge_pairs: bool = True
    """Accept both sides seen only as edges of a top face of a body standing on the table (a box
    whose faces across the closing axis are both edge-on to the camera), at a low quality; see contacts.py."""
    table_clearance: float = 0.004
    low_grip_gap: float = 0.0
    """A hand rejected whose closed tips end at most this above the table is re-checked gripping where
    the pads end up closed, below the open tips (``filters._closing``): it holds a low body by its
    lower part.  0: never (frontal hands' tips do not point at the table), metres."""
    low_grip_patch: float = 0.015
    """``min_patch`` of such a low grip.  Seen from above, a 30 mm body's side is a steep strip whose
    lower part the view misses; what is left with normals in the cone spans about 10-15 mm, metres."""
    # scoring
    weights: dict[str, float] = field(default_factory=lambda: {
        "antipodal": 0.25, "centring": 0.15, "approach": 0.15, "clearance": 0.10, "balance": 0.20,
        "reach": 0.15})
    min_separation: float = 0.008
    """Grasps closer than this (and within ``min_separation_angle``) to a better one are dropped."""
    min_separation_angle: float = math.radians(15.0)


_SECTIONS = ("approach", "sampling", "filters", "scoring")


def load_config(name: str, config_dir: Path | None = None) -> GraspConfig:
    """Read ``<config_dir>/<name>.yaml`` into a :class:`GraspConfig`.

    Raises:
        BackendError: PRECONDITION/BACKEND_ERROR for an unknown config name or a bad key.
    """
    folder = Path(config_dir) if config_dir is not None else CONFIG_DIR
    path = folder / f"{name}.yaml"
    if not path.is_file():
        known = sorted(p.stem for p in folder.glob("*.yaml"))
        raise BackendError(FailureKind.PRECONDITION, Code.BACKEND_ERROR,
                           f"unknown grasp config '{name}'; known: {', '.join(known) or '(none)'}")
    return config_from_dict(name, _read_sections(path, folder), source=path.name)


def _read_sections(path: Path, folder: Path, seen: tuple[str, ...] = ()) -> dict[str, Any]:
    """Return the sections of the config file at ``path``, with those of the config it ``extends``
    (a name in ``folder``) under them: a variant of a config states only what it changes."""
    data = yaml.safe_load(path.read_text()) or {}
    base = data.pop("extends", None)
    if base is None:
        return data
    base_path = folder / f"{base}.yaml"
    if path.stem in seen or not base_path.is_file():
        why = "extends itself" if path.stem in seen else f"extends unknown config '{base}'"
        raise BackendError(FailureKind.PRECONDITION, Code.BACKEND_ERROR, f"{path.name}: {why}")
    merged = _read_sections(base_path, folder, (*seen, path.stem))
    for section, values in data.items():
        merged[section] = {**(merged.get(section) or {}), **values} if isinstance(values, dict) else values
    return merged


def config_from_dict(name: str, data: dict[str, Any], source: str = "<dict>") -> GraspConfig:
    """Build a config from the sectioned mapping a YAML file holds."""
    known = {f.name for f in dataclasses.fields(GraspConfig)}
    flat: dict[str, Any] = {"name": name}
    for section, values in data.items():
        if section not in _SECTIONS or not isinstance(values, dict):
            raise BackendError(FailureKind.PRECONDITION, Code.BACKEND_ERROR,
                               f"{source}: unknown section '{section}'; sections: {', '.join(_SECTIONS)}")
        for key, value in values.items():
            if key not in known or key == "name":
                raise BackendError(FailureKind.PRECONDITION, Code.BACKEND_ERROR,
                                   f"{source}: unknown key '{section}.{key}'")
            flat[key] = tuple(value) if isinstance(value, list) else value
    if "weights" in flat:
        flat["weights"] = {**GraspConfig().weights, **dict(flat["weights"])}
    return GraspConfig(**flat)


def approach_directions(config: GraspConfig, points: np.ndarray) -> np.ndarray:
    """Return the preferred approach (S, 3) for grasps at ``points`` (S, 3), link_base.

    'radial' points horizontally from the arm base's z axis to each point, then
    tilts down by ``direction_down`` (FRIDA's frontal (1, 0, 0) and shelf
    (1, 0, -0.25), but relative to where the object is, since in the sim the
    table lies along -y).
    """
    if isinstance(config.direction, str):
        if config.direction != "radial":
            raise BackendError(FailureKind.PRECONDITION, Code.BACKEND_ERROR,
                               f"config '{config.name}': direction must be a vector or 'radial'")
        d = np.zeros_like(points)
        d[:, :2] = points[:, :2]
        d[:, :2] /= np.maximum(np.linalg.norm(d[:, :2], axis=1, keepdims=True), 1e-9)
        d[:, 2] = config.direction_down
    else:
        d = np.broadcast_to(np.asarray(config.direction, dtype=np.float64), points.shape).copy()
    return d / np.linalg.norm(d, axis=1, keepdims=True)

