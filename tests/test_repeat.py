"""Missions repeat at any machine load: nothing scored waits on the clock (DESIGN.md)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from envs.bench import busy_load
from envs.mission import TIMING_FIELDS


def _mission(out) -> dict:
    cmd = [sys.executable, "-m", "envs.cli", "navigate", "--preset", "lab", "--perception", "ours"]
    done = subprocess.run([*cmd, "--out", str(out), "--json"], capture_output=True, text=True, check=True)
    metrics = json.loads(done.stdout)
    return {k: v for k, v in metrics.items() if k not in (*TIMING_FIELDS, "report")}


@pytest.mark.slow  # two CLI missions beside two busy processes; bench mission --load checks it too
def test_a_mission_prints_the_same_json_beside_two_busy_processes(tmp_path):
    quiet = _mission(tmp_path / "quiet")
    with busy_load(2) as procs:
        loaded = _mission(tmp_path / "loaded")
        assert all(p.poll() is None for p in procs)  # the load ran throughout
    assert quiet["candidates"] and quiet["voxels"] > 0
    assert loaded == quiet
