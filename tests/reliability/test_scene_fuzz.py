"""Property: any generated scene document loads to a checked spec, or to a SceneError whose every
problem is located in the file; a spec that loads lays out (or reports no room) for any seed.

Nothing else may escape the scene loader and checker: no YAMLError, KeyError, TypeError or
ValueError.  By default a few hundred documents; ``-m slow`` runs 10,000.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from frida_bt.backends.sim import scenes
from frida_bt.backends.sim.objects import LIBRARY
from frida_bt.backends.sim.scene_check import OBJECT_KEYS, TOP_KEYS, SceneError
from frida_bt.backends.sim.scenes import LayoutError

NUMBERS = st.one_of(st.floats(-1.5, 1.5), st.integers(-3, 9), st.floats(allow_nan=True, allow_infinity=True))
SCALARS = st.one_of(st.none(), st.booleans(), NUMBERS, st.text(max_size=6),
                    st.sampled_from(["table", "shelf", "floor", "low", "high", "nav_pose", "table_stare", "x.obj"]))
PAIRS = st.one_of(st.lists(NUMBERS, min_size=2, max_size=2), st.lists(SCALARS, max_size=3), SCALARS)
VALUES = st.one_of(SCALARS, PAIRS, st.dictionaries(st.sampled_from(["centre", "size", "x", "y", "kind"]), PAIRS,
                                                   max_size=2))
OBJECT = st.dictionaries(
    st.sampled_from([*OBJECT_KEYS, "colour"]),
    st.one_of(st.sampled_from([*LIBRARY, "mesh", "urdf", "nope"]), NUMBERS, SCALARS, PAIRS),
    max_size=6,
)
NEAR_VALID_OBJECT = st.fixed_dictionaries(
    {"kind": st.sampled_from(list(LIBRARY))},
    optional={"x": st.floats(-0.6, 0.6), "y": st.floats(-1.0, 0.0), "yaw": NUMBERS, "name": st.sampled_from("abc"),
              "support": st.sampled_from(["table", "shelf"]), "level": st.integers(-1, 3),
              "distractor": st.booleans()},
)
TABLE = st.fixed_dictionaries({}, optional={"centre": PAIRS, "size": PAIRS, "top_z": NUMBERS, "legs": SCALARS})
SHELF = st.one_of(st.none(), SCALARS, st.fixed_dictionaries(
    {}, optional={"centre": PAIRS, "size": PAIRS, "levels": st.lists(NUMBERS, max_size=3), "height": NUMBERS}))
SPECIFIC = {
    "name": st.one_of(st.text(max_size=8), SCALARS),
    "table": st.one_of(TABLE, SCALARS),
    "shelf": SHELF,
    "area": st.one_of(st.fixed_dictionaries({}, optional={"x": PAIRS, "y": PAIRS}), SCALARS),
    "objects": st.one_of(st.lists(st.one_of(OBJECT, NEAR_VALID_OBJECT, SCALARS), max_size=5), SCALARS),
    "distractors": st.one_of(VALUES, st.fixed_dictionaries({}, optional={"count": PAIRS, "kinds": st.lists(
        st.sampled_from([*LIBRARY, "nope"]), max_size=3)})),
    "clutter": st.one_of(st.sampled_from(["low", "medium", "high", "lots"]), SCALARS),
    "robot": st.one_of(st.sampled_from(["nav_pose", "table_stare", "nope"]), st.lists(NUMBERS, max_size=7), SCALARS),
}
DOCS = st.fixed_dictionaries({}, optional={**{k: VALUES for k in TOP_KEYS}, **SPECIFIC, "objets": VALUES})
FAST = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
MANY = settings(max_examples=10_000, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def load_or_locate(text: str, seed: int) -> None:
    """Write ``text`` as a scene file and check what loading and laying it out give."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "scene.yaml"
        path.write_text(text)
        try:
            spec = scenes.load_spec(path)
        except SceneError as e:
            assert e.problems, "a SceneError lists its problems"
            for p in e.problems:
                assert p.mark.file == str(path) and p.mark.line >= 1 and p.mark.column >= 1, str(p)
            return
        assert isinstance(spec, dict)
        try:
            layout = scenes.generate(path, seed)
        except LayoutError:
            return  # a valid scene with no room for an object at this seed: benches skip it
        assert len(layout.objects) >= len(spec.get("objects") or [])


def _check(doc: dict, seed: int, flow: bool) -> None:
    load_or_locate(yaml.safe_dump(doc, allow_unicode=True, default_flow_style=flow), seed)


@FAST
@given(DOCS, st.integers(0, 2**32 - 1), st.booleans())
@example({"objects": [{"kind": [0.0, 0.0]}]}, 0, False)  # found by the 10,000: an unhashable kind raised TypeError
def test_a_generated_scene_loads_or_reports_located_problems(doc: dict, seed: int, flow: bool) -> None:
    _check(doc, seed, flow)


@pytest.mark.slow
@MANY
@given(DOCS, st.integers(0, 2**32 - 1), st.booleans())
def test_ten_thousand_generated_scenes_load_or_report_located_problems(doc: dict, seed: int, flow: bool) -> None:
    _check(doc, seed, flow)
