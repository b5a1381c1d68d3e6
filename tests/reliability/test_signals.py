"""Ctrl-C and SIGTERM stop a run safely: exit 128 + the signal, the partial result kept as CANCELED."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

# A pick whose detect takes 20 s of sim time, paced to the wall clock: the run is surely
# still going when the signal comes, and the signal comes once the trace shows a tick.
SLOW_PICK = ["-b", "fake", "--realtime", "--inject", "detect=ok~20"]


def _wait_for_first_tick(trace: Path, proc: subprocess.Popen[str]) -> None:
    deadline = time.monotonic() + 120  # a guard against a hung child only; the test never waits on speed
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
        if trace.exists():
            kinds = [json.loads(line)["kind"] for line in trace.read_text().splitlines() if line.endswith("}")]
            if "tick" in kinds:
                return
        time.sleep(0.05)
    pytest.fail("the run never ticked")


@pytest.mark.parametrize(("signum", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_cancels_the_run_and_keeps_the_partial_result(tmp_path: Path, repo_root: Path,
                                                               signum: int, code: int) -> None:
    exe = Path(sys.executable).with_name("frida-bt")
    out, trace = tmp_path / "out.json", tmp_path / "t.jsonl"
    proc = subprocess.Popen([str(exe), "run", str(repo_root / "trees/pick.yaml"), "object=bottle", "-q",
                             "--json", str(out), "--trace", str(trace), *SLOW_PICK],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for_first_tick(trace, proc)
        proc.send_signal(signum)
        _, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == code, stderr
    assert "Traceback" not in stderr
    result = json.loads(out.read_text())
    assert result["status"] == "CANCELED"
    assert result["failure"]["kind"] == "CANCELED" and result["failure"]["code"] == "CANCELED"
    records = [json.loads(line) for line in trace.read_text().splitlines()]
    assert records[-1]["kind"] == "end" and records[-1]["status"] == "CANCELED"
    # The safe stop: the running detect was canceled and the arm stopped.
    stopping = records[-1].get("calls", [])
    assert {"backend": "perception", "method": "detect", "outcome": "CANCELED"} in [
        {k: c[k] for k in ("backend", "method", "outcome")} for c in stopping]
    assert any(c["backend"] == "motion" and c["method"] == "stop" for c in stopping)
