"""The code in docs/embedding.md runs as written."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parents[2] / "docs" / "embedding.md"


def _blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)


@pytest.mark.parametrize("index", range(len(_blocks())))
def test_doc_example_runs(index: int, repo_root: Path, monkeypatch: pytest.MonkeyPatch,
                          capsys: pytest.CaptureFixture[str]) -> None:
    if not (repo_root / "trees" / "pick.yaml").exists():
        pytest.skip("trees/pick.yaml is not written yet")
    monkeypatch.chdir(repo_root)
    scope: dict[str, object] = {"__name__": "embedding_example"}
    exec(compile(_blocks()[index], f"{DOC}:block{index}", "exec"), scope)  # noqa: S102 - our own doc's code
    printed = capsys.readouterr().out
    if index == 0:
        assert printed.startswith("picked bottle at (")
        assert scope["host"].status.value == "SUCCESS"  # type: ignore[attr-defined]
    else:
        assert printed.startswith("SUCCESS None ")
