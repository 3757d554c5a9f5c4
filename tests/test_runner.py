"""The experiment runner: resume after a kill, regress, the shipped baseline, Ray."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from envs import runner
from envs.runner import read_results, regress, run_experiment, summarize

ASSETS = Path(__file__).resolve().parents[1] / "assets"


def _fake_result(m):
    return {
        "key": m.key,
        "scene": m.scene,
        "perception": m.perception,
        "planner": m.planner,
        "grounding_precision": 1.0,
        "grounding_recall": 0.5,
        "success": 1.0,
        "spl": 0.8,
        "per_class": {"chair": {"gt": 2, "generated": 1, "valid": 1, "covered": 1}},
        "collisions": 0,
        "plan_ms_median": 1.0,
        "path_length": 1.0,
        "seconds": 0.0,
        "candidates": [],
    }


def test_resume_after_a_kill_neither_duplicates_nor_loses_missions(tmp_path, monkeypatch):
    exp = tmp_path / "exp.yaml"
    exp.write_text("name: t\nscenes: {seeds: [1, 2, 3]}\nperception: [oracle, ours]\n")
    calls = []

    def killed_after_two(m):
        if len(calls) == 2:
            raise KeyboardInterrupt  # the run is killed during its third mission
        calls.append(m.key)
        return _fake_result(m)

    monkeypatch.setattr(runner, "run_one", killed_after_two)
    with pytest.raises(KeyboardInterrupt):
        run_experiment(exp, tmp_path / "out", progress=False)
    assert [r["key"] for r in read_results(tmp_path / "out" / "results.jsonl")] == calls
    with open(tmp_path / "out" / "results.jsonl", "a") as f:
        f.write('{"key": "torn')  # a line half written when the kill came
    with pytest.raises(ValueError, match="--resume"):
        run_experiment(exp, tmp_path / "out", progress=False)
    monkeypatch.setattr(runner, "run_one", lambda m: (calls.append(m.key), _fake_result(m))[1])
    summary = run_experiment(exp, tmp_path / "out", resume=True, progress=False)
    keys = [r["key"] for r in read_results(tmp_path / "out" / "results.jsonl")]
    assert len(keys) == len(set(keys)) == 6 and sorted(keys) == sorted(set(calls))
    assert summary["missions"] == 6 and summary["models"]["ours"]["grounding_recall"] == 0.5
    assert (tmp_path / "out" / "report.html").read_text().startswith("<!doctype html>")


def test_bad_experiments_are_named(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("scenes: {seeds: [1]}\nplanners: [astar]\n")
    with pytest.raises(ValueError, match="planner 'astar'"):
        runner.load_experiment(bad)
    bad.write_text("scenes: {}\n")
    with pytest.raises(ValueError, match="scenes"):
        runner.load_experiment(bad)
    bad.write_text("scenes: {seeds: [1]}\ntargts: [chair]\n")
    with pytest.raises(ValueError, match="unknown keys"):
        runner.load_experiment(bad)


def test_regress_fails_on_a_lowered_metric_and_passes_on_an_equal_one(tmp_path):
    from envs.cli import main

    mission = runner.Mission("seed:1", "ours", "rrtconnect", ("chair",), "survey", 0)
    base = summarize("b", [_fake_result(mission)])
    lower = json.loads(json.dumps(base))
    lower["models"]["ours"]["grounding_recall"] = 0.3
    assert regress(base, base, {}) == []
    assert [f[:2] for f in regress(base, lower, {})] == [("ours", "grounding_recall")]
    assert regress(base, lower, {"grounding_recall": 0.25}) == []
    b, c = tmp_path / "b.json", tmp_path / "c.json"
    b.write_text(json.dumps(base))
    c.write_text(json.dumps(lower))
    assert main(["regress", "--baseline", str(b), "--current", str(b)]) == 0
    assert main(["regress", "--baseline", str(b), "--current", str(c)]) == 1
    loose = ["--tolerance", "grounding_recall=0.3"]
    assert main(["regress", "--baseline", str(b), "--current", str(c), *loose]) == 0


def test_the_regression_experiment_holds_its_baseline(tmp_path):
    """The shipped experiment (lab: oracle and ours) against assets/baselines/small.json: a
    perception or navigation change that lowers grounding fails here."""
    summary = run_experiment(ASSETS / "experiments" / "small.yaml", tmp_path, progress=False)
    baseline = json.loads((ASSETS / "baselines" / "small.json").read_text())
    # one candidate of the lab's eight may flip between processes (float-level differences in
    # CPU inference): tolerate exactly that, catch anything more
    one = {"grounding_precision": 0.13, "grounding_recall": 0.13}
    assert regress(baseline, summary, one) == []


def test_ray_executor_runs_missions_on_a_local_ray(tmp_path):
    ray = pytest.importorskip("ray")
    exp = tmp_path / "exp.yaml"
    exp.write_text("name: r\nscenes: {presets: [lab]}\ntargets: [chair]\nperception: [oracle]\n")
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    try:
        summary = run_experiment(exp, tmp_path / "out", executor="ray", progress=False)
    finally:
        ray.shutdown()
    assert summary["models"]["oracle"]["grounding_recall"] == 1.0
