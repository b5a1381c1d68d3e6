"""Packaging beyond what pyproject.toml can say: the repo's trees/ ship as frida_bt/tree_files/.

The trees stay where users, docs and tests name them (trees/pick.yaml); an installed
wheel carries the same files as the package folder frida_bt/tree_files, which
frida_bt.trees.paths finds for the name frida:pick.yaml (pyproject.toml's
package-data lists its files).  Everything else is in pyproject.toml.
"""

from setuptools import find_packages, setup

PACKAGED_TREES = "frida_bt.tree_files"

setup(
    packages=[*find_packages(include=["frida_bt", "frida_bt.*"]), PACKAGED_TREES],
    package_dir={PACKAGED_TREES: "trees"},
)
