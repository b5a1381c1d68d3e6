"""Testing helpers for users' own trees: golden renders and golden traces.

The pytest plugin (:mod:`frida_bt.testing.plugin`, registered through the
``pytest11`` entry point) provides the fixtures; :mod:`frida_bt.testing.goldens`
holds the comparison logic, usable without pytest.
"""
