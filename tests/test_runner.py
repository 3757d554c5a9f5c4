"""The experiment runner: resume after a kill, regress, the shipped baseline, Ray."""

from __future__ import annotations

import argparse
import dataclasses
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
        "stop_precision": 1.0,
        "stop_recall": 0.5,
        "chance_stop_precision": 0.25,
        "success": 1.0,
        "spl": 0.8,
        "per_class": {
            "chair": {
                "gt": 2,
                "generated": 1,
                "valid": 1,
                "covered": 1,
                "duplicates": 0,
                "wrong_object": 0,
                "stop_valid": 1,
                "stop_covered": 1,
                "chance_stop_precision": 0.25,
            }
        },
        "per_query": [{"class": "chair", "success": 1.0, "spl": 0.8}],
        "absent_classes": [],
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


def test_keys_of_seeded_scenes_name_the_layout_version(tmp_path, monkeypatch):
    # a seed that gives another layout after a generator change must not resume an old result
    seeded = runner.Mission("seed:3", "ours", "rrtconnect", ("chair",), "frontier", 0)
    preset = dataclasses.replace(seeded, scene="preset:lab")
    assert seeded.key.endswith("|layout=2") and "layout" not in preset.key
    monkeypatch.setattr(runner, "LAYOUT_VERSION", 3)
    assert seeded.key.endswith("|layout=3")


def test_depth_noise_rows_are_missions_of_their_own(tmp_path):
    exp = tmp_path / "noise.yaml"
    exp.write_text("scenes: {seeds: [1]}\nperception: [ours, oracle]\ndepth_noise: [false, true]\n")
    _, missions = runner.load_experiment(exp)
    assert sorted(m.row for m in missions) == ["oracle", "oracle + depth noise", "ours", "ours + depth noise"]
    assert len({m.key for m in missions}) == 4
    assert all(m.exploration == "frontier" for m in missions)  # the default: no ground truth
    quiet = [m for m in missions if not m.depth_noise]
    assert all("depth_noise" not in m.key for m in quiet)  # earlier results keep their keys
    noisy = [m for m in missions if m.depth_noise]
    assert all(
        "depth_noise|depth_filter|style=home|tight_margin=0.04|second_look=0.5|look_back|go_again|bars="
        in m.key
        and m.key.endswith("|layout=2")
        for m in noisy
    )
    exp.write_text("scenes: {seeds: [1]}\ndepth_noise: [true]\ndepth_filter: false\n")
    (raw,) = runner.load_experiment(exp)[1]
    # raw noisy depth keeps the key results had before the filter existed
    assert raw.row == "ours + depth noise, unfiltered" and "depth_filter" not in raw.key
    import envs.mission

    seen = {}

    class Stop(Exception):
        pass

    def fake_run_mission(scene, config, progress=True):
        seen.update(noise=config.depth_noise, smooth=config.depth_filter)
        raise Stop

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(envs.mission, "run_mission", fake_run_mission)
        with pytest.raises(RuntimeError, match="Stop"):
            runner.run_one(raw)
    assert seen == {"noise": True, "smooth": False}
    exp.write_text("scenes: {seeds: [1]}\ndepth_filter: maybe\n")
    with pytest.raises(ValueError, match="depth_filter must be true or false"):
        runner.load_experiment(exp)
    exp.write_text("scenes: {seeds: [1]}\ndepth_noise: [maybe]\n")
    with pytest.raises(ValueError, match="depth_noise must be true, false"):
        runner.load_experiment(exp)
    exp.write_text("scenes: {seeds: [1]}\nexploration: oracle\n")
    with pytest.raises(ValueError, match="exploration must be one of frontier, survey"):
        runner.load_experiment(exp)
    # rows pool apart in the summary
    line = {"per_class": {}, "per_query": [], "coverage": 0.9, "explore_path_m": 10.0, "dropped": []}
    results = [
        {**line, "key": m.key, "row": m.row, "scene": m.scene, "perception": m.perception} for m in missions
    ]
    assert sorted(summarize("n", results)["models"]) == sorted(m.row for m in missions)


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
    # a drop of exactly the tolerance passes (0.40 - 0.35 is 0.05000000000000004 in floats)
    at, edge = json.loads(json.dumps(base)), json.loads(json.dumps(base))
    at["models"]["ours"]["grounding_precision"], edge["models"]["ours"]["grounding_precision"] = 0.40, 0.35
    assert regress(at, edge, {}) == []
    # failed missions are left out of the current table: they fail the check
    c.write_text(json.dumps(base | {"failed": [{"key": "k", "error": "RuntimeError: x"}]}))
    assert main(["regress", "--baseline", str(b), "--current", str(c)]) == 1
    # a baseline row without a metric, or not a row at all, is bad input
    with pytest.raises(ValueError, match="has no spl"):
        regress(
            {"models": {"ours": {k: v for k, v in base["models"]["ours"].items() if k != "spl"}}}, base, {}
        )
    with pytest.raises(ValueError, match="is not a summary row"):
        regress({"models": {"ours": 3}}, base, {})


def test_the_regression_experiment_holds_its_baseline(tmp_path):
    """The shipped experiment (lab: oracle and ours) against assets/baselines/small.json: a
    perception or navigation change that lowers grounding fails here."""
    summary = run_experiment(ASSETS / "experiments" / "small.yaml", tmp_path, progress=False)
    baseline = json.loads((ASSETS / "baselines" / "small.json").read_text())
    # missions repeat exactly (one torch thread, iteration-budget planning): the default
    # tolerances, and the same counts per class
    assert regress(baseline, summary, {}) == []
    for model, b in baseline["models"].items():
        assert summary["models"][model]["per_class"] == b["per_class"], model


@pytest.mark.slow  # starting ray takes two minutes on a loaded 2-core machine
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


def test_a_changed_plan_seed_or_bar_is_another_mission_on_resume(tmp_path, monkeypatch):
    exp = tmp_path / "exp.yaml"
    exp.write_text("name: t\nscenes: {seeds: [1]}\nperception: [ours]\nplan_seed: 0\n")
    ran = []
    monkeypatch.setattr(runner, "run_one", lambda m: (ran.append(m.key), _fake_result(m))[1])
    run_experiment(exp, tmp_path / "out", progress=False)
    exp.write_text("name: t\nscenes: {seeds: [1]}\nperception: [ours]\nplan_seed: 7\n")
    summary = run_experiment(exp, tmp_path / "out", resume=True, progress=False)
    exp.write_text("name: t\nscenes: {seeds: [1]}\nperception: [ours]\nplan_seed: 7\nmin_confidence: 0.3\n")
    run_experiment(exp, tmp_path / "out", resume=True, progress=False)
    assert len(ran) == 3 and len(set(ran)) == 3 and "seed=7" in ran[1] and "min_confidence=0.3" in ran[2]
    assert summary["missions"] == 1  # the seed-0 result is kept on disk but not summarised


def test_resume_after_an_edit_reruns_exactly_the_changed_missions(tmp_path, monkeypatch, capsys):
    """The policy: the run folder records the experiment's hash; --resume on an edited
    experiment runs exactly the missions whose key changed, keeps the others, says so in one
    line, and the summary holds only the edited experiment's missions and classes."""
    exp = tmp_path / "exp.yaml"
    exp.write_text("name: t\nscenes: {seeds: [1, 2]}\nperception: [oracle, ours]\ntargets: [chair]\n")
    ran = []

    def fake(m):
        ran.append(m.key)
        cls = m.targets[0]
        r = _fake_result(m)
        return r | {
            "per_class": {cls: r["per_class"]["chair"]},
            "per_query": [{"class": cls, "success": 1.0, "spl": 0.8}],
        }

    monkeypatch.setattr(runner, "run_one", fake)
    out = tmp_path / "out"
    run_experiment(exp, out, progress=False)
    first = json.loads((out / "run.json").read_text())
    import hashlib

    assert first["experiment_sha256"] == hashlib.sha256(exp.read_bytes()).hexdigest()
    assert len(ran) == 4 and sorted(first["missions"]) == sorted(ran)
    capsys.readouterr()
    # one scene swapped and one model's targets unchanged: only the missions on scene 3 are new
    exp.write_text("name: t\nscenes: {seeds: [1, 3]}\nperception: [oracle, ours]\ntargets: [chair]\n")
    summary = run_experiment(exp, out, resume=True, progress=False)
    assert ran[4:] == [k for k in json.loads((out / "run.json").read_text())["missions"] if "seed:3|" in k]
    assert len(ran) == 6 and summary["missions"] == 4
    err = capsys.readouterr().err
    assert "changed since this run began" in err and "2 missions to run, 2 kept, 2 earlier results" in err
    # the targets are in every key: all missions run again, and no chair is left in the summary
    exp.write_text("name: t\nscenes: {seeds: [1, 3]}\nperception: [oracle, ours]\ntargets: [bed]\n")
    summary = run_experiment(exp, out, resume=True, progress=False)
    assert len(ran) == 10 and all("|bed|" in k for k in ran[6:])
    assert summary["targets"] == ["bed"] and summary["missions"] == 4
    for model in summary["models"].values():
        assert set(model["per_class"]) == {"bed"}
    assert "4 missions to run, 0 kept, 6 earlier results" in capsys.readouterr().err
    # an unchanged experiment runs nothing and says nothing
    run_experiment(exp, out, resume=True, progress=False)
    assert len(ran) == 10 and "changed" not in capsys.readouterr().err


def test_a_summary_never_reports_a_class_its_experiment_did_not_query(tmp_path, monkeypatch):
    exp = tmp_path / "exp.yaml"
    exp.write_text("name: t\nscenes: {seeds: [1]}\nperception: [ours]\ntargets: [chair]\n")

    def with_a_stray_class(m):
        r = _fake_result(m)
        stray = r["per_class"]["chair"] | {"gt": 5, "generated": 3, "valid": 0}
        return r | {
            "per_class": {"chair": r["per_class"]["chair"], "sofa": stray},
            "per_query": [*r["per_query"], {"class": "sofa", "success": 0.0, "spl": 0.0}],
            "absent_classes": ["bed"],
        }

    monkeypatch.setattr(runner, "run_one", with_a_stray_class)
    summary = run_experiment(exp, tmp_path / "out", progress=False)
    ours = summary["models"]["ours"]
    assert set(ours["per_class"]) == {"chair"} and ours["queries"] == 1
    assert ours["grounding_precision"] == 1.0 and summary["absent_classes"] == {}
    assert "sofa" not in (tmp_path / "out" / "summary.md").read_text()


def test_a_damaged_results_file_is_refused_before_any_mission(tmp_path, monkeypatch):
    exp = tmp_path / "exp.yaml"
    exp.write_text("name: t\nscenes: {seeds: [1]}\nperception: [ours]\n")
    monkeypatch.setattr(runner, "run_one", lambda m: pytest.fail("a mission ran"))
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.jsonl").write_text('{"key": "a"}\nnot json\n{"key": "b"}\n')
    with pytest.raises(ValueError, match="line 2 is not a mission result"):
        run_experiment(exp, out, resume=True, progress=False)
    assert (out / "results.jsonl").read_text() == '{"key": "a"}\nnot json\n{"key": "b"}\n'


def _candidate(cls: str, conf: float, verdict: str, inst: int | None, size: int = 9) -> dict:
    """A mission result's candidate record, as the confidence replay reads it."""
    return {"class": cls, "confidence": conf, "verdict": verdict, "cluster_instance": inst, "size": size}


def test_the_confidence_replay_revives_a_duplicate_whose_claimer_is_dropped():
    from envs.tuning import choose_min_confidence, replay

    def cand(conf, verdict, inst):
        return _candidate("chair", conf, verdict, inst)

    result = {
        "scene": "seed:1000",
        "perception": "rgbd_fusion",
        "min_confidence": 0.0,
        "per_class": {"chair": {"gt": 2}},
        "candidates": [
            cand(0.3, "valid", 5),  # low confidence: dropped at a bar of 0.4
            cand(0.9, "duplicate", 5),  # then valid: it claims instance 5
            cand(0.5, "wrong_object", None),
            cand(0.2, "stop_outside", 6),
        ],
    }
    assert replay(result, 0.0) == (4, 1, 1)
    assert replay(result, 0.4) == (2, 1, 1)
    assert replay(result, 0.6) == (1, 1, 1)
    # a duplicate whose own stop lay outside its instance's region stays invalid without its
    # claimer: it would have scored stop_outside at the bar
    outside = dict(result, candidates=[dict(c) for c in result["candidates"]])
    outside["candidates"][1]["stop_in_region"] = False
    assert replay(outside, 0.0) == (4, 1, 1)
    assert replay(outside, 0.4) == (2, 0, 0)
    choice = choose_min_confidence([result])["mappings"]["fused"]
    assert choice["chosen"] == 0.55  # precision 1, recall 1/2: the lowest bar that drops the fragment
    with pytest.raises(ValueError, match="without a bar"):
        choose_min_confidence([result | {"min_confidence": 0.45}])


def test_a_bar_by_cluster_size_is_chosen_only_where_it_scores_better():
    from envs.tuning import choose_min_confidence, replay
    from nav.goals import ConfidenceBar

    def cand(conf, verdict, inst, size):
        return _candidate("sofa", conf, verdict, inst, size)

    result = {
        "scene": "seed:1000",
        "perception": "ours",
        "min_confidence": 0.0,
        "per_class": {"sofa": {"gt": 2}},
        "candidates": [
            cand(0.9, "valid", 1, 80),
            cand(0.6, "wrong_object", None, 60),  # a fragment: above the big sofa's mean
            cand(0.45, "valid", 2, 1200),  # a big, right cluster diluted by its boundary
        ],
    }
    assert replay(result, ConfidenceBar(0.7, 0.4, 1000)) == (2, 2, 2)
    assert replay(result, 0.7) == (1, 1, 1)
    choice = choose_min_confidence([result])["mappings"]["refine3d"]
    assert choice["chosen"] == {"small": 0.65, "large": 0.45, "large_size": 1000}
    assert choice["chosen_score"]["precision"] == 1.0 and choice["chosen_score"]["recall"] == 1.0
    # without the big cluster a flat bar does as well, and the flat bar is kept
    flat = choose_min_confidence([result | {"candidates": result["candidates"][:2]}])["mappings"]["refine3d"]
    assert flat["chosen"] == 0.65


def test_a_class_gets_a_bar_of_its_own_only_where_it_scores_strictly_better():
    """A rare class whose right clusters are all unsure (toilets) gets a lower bar of its own;
    a class whose best bar is the mapping's keeps it; a bar that only ties is not taken."""
    from envs.tuning import choose_min_confidence, replay
    from nav.goals import ConfidenceBar

    result = {
        "scene": "seed:1000",
        "perception": "ours",
        "min_confidence": 0.0,
        "per_class": {"chair": {"gt": 2}, "toilet": {"gt": 2}},
        "candidates": [
            _candidate("chair", 0.95, "valid", 1),
            _candidate("chair", 0.9, "valid", 2),
            _candidate("chair", 0.8, "wrong_object", None),  # chairs need 0.85
            _candidate("chair", 0.6, "wrong_object", None),
            _candidate("toilet", 0.7, "valid", 3),  # right but unsure: a chair bar drops it
            _candidate("toilet", 0.65, "valid", 4),
        ],
    }
    choice = choose_min_confidence([result])["mappings"]["refine3d"]
    assert choice["without_classes"]["bar"] == 0.65  # one bar for both: a false chair passes
    assert choice["chosen"] == {"small": 0.65, "large": None, "large_size": None, "classes": {"chair": 0.85}}
    assert choice["chosen_score"]["precision"] == 1.0 and choice["chosen_score"]["recall"] == 1.0
    bar = ConfidenceBar(0.85, classes=(("toilet", ConfidenceBar(0.6)),))
    assert replay(result, bar) == (4, 4, 4) and replay(result, 0.85) == (2, 2, 2)
    # the toilets alone: every bar up to 0.65 ties, the flat rule takes the lowest, and no
    # class bar is added, since none scores better than the mapping's
    alone = result | {"per_class": {"toilet": {"gt": 2}}, "candidates": result["candidates"][4:]}
    choice = choose_min_confidence([alone])["mappings"]["refine3d"]
    assert choice["chosen"] == 0.0 and "classes" not in str(choice["chosen"])


def test_choose_confidence_writes_the_bars_and_the_sweep_they_came_from(tmp_path):
    """The file a model set's bars are read from names, per entry, the results and the
    experiment that chose it; only the missions of the run's last experiment count."""
    from envs.cli.runs import cmd_choose_confidence
    from envs.mission import confidence_bars

    def record(key, conf):
        cands = [_candidate("chair", conf, "valid", 1), _candidate("chair", 0.5, "wrong_object", None)]
        return {"key": key, "scene": "seed:1000", "perception": "ours", "min_confidence": 0.0,
                "per_class": {"chair": {"gt": 1}}, "candidates": cands}  # fmt: skip

    run = tmp_path / "val"
    run.mkdir()
    lines = [record("a", 0.9), record("stale", 0.4)]  # a result of an earlier, edited sweep
    (run / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in lines))
    (run / "run.json").write_text(json.dumps({"experiment": "exp.yaml", "missions": ["a"]}))
    out = tmp_path / "set" / "min_confidence.json"
    out.parent.mkdir()
    cmd_choose_confidence(argparse.Namespace(results=str(run / "results.jsonl"), out=str(out)))
    written = json.loads(out.read_text())
    assert written["sources"] == {
        "refine3d": f"privnav choose-confidence {run / 'results.jsonl'}, the missions of exp.yaml"
    }
    bar = confidence_bars(str(out.parent))["refine3d"]
    assert 0.5 < bar.small <= 0.9  # the wrong cluster at 0.5 is cut, the stale 0.4 is not counted


def test_models_that_share_a_mapping_each_get_a_bar_chosen_on_their_own_missions():
    """The baselines share the fused mapping, and their confidences differ: each gets its own
    bar (``fused:<model>``) beside the pooled one, and a mission reads its own (``bar_for``)."""
    from envs.mission import bar_for, confidence_bars
    from envs.tuning import choose_min_confidence
    from nav.goals import ConfidenceBar

    def result(model, candidates):
        return {
            "scene": "seed:1000",
            "perception": model,
            "min_confidence": 0.0,
            "per_class": {"chair": {"gt": 2}},
            "candidates": candidates,
        }

    sure = result(  # right clusters sure, a wrong one at 0.8
        "depth_only",
        [_candidate("chair", 0.95, "valid", 1), _candidate("chair", 0.9, "valid", 2)]
        + [_candidate("chair", 0.8, "wrong_object", None)],
    )
    unsure = result(  # right clusters at 0.5-0.6, nothing wrong
        "ulr_only", [_candidate("chair", 0.6, "valid", 1), _candidate("chair", 0.5, "valid", 2)]
    )
    mappings = choose_min_confidence([sure, unsure])["mappings"]
    assert set(mappings) == {"fused", "fused:depth_only", "fused:ulr_only"}
    assert mappings["fused:depth_only"]["chosen"] == 0.85 and mappings["fused:ulr_only"]["chosen"] == 0.0
    assert mappings["fused:depth_only"]["models"] == ["depth_only"]
    assert mappings["fused:depth_only"]["chosen_score"]["f1"] == 1.0
    assert mappings["fused"]["chosen_score"]["f1"] < 1.0  # no one bar serves both
    # one model per mapping: no bar of its own, the mapping's is its
    assert set(choose_min_confidence([sure])["mappings"]) == {"fused"}
    bars = {"fused": ConfidenceBar(0.5), "fused:depth_only": ConfidenceBar(0.85)}
    assert bar_for(bars, "fused", "depth_only") == ConfidenceBar(0.85)
    assert bar_for(bars, "fused", "rgbd_fusion") == ConfidenceBar(0.5)
    with pytest.raises(KeyError):
        bar_for(bars, "refine3d", "ours")
    shipped = confidence_bars()
    assert bar_for(shipped, "fused", "depth_only") is shipped["fused:depth_only"] != shipped["fused"]


def test_absent_classes_are_listed_per_scene_and_said_once(tmp_path, monkeypatch, capsys):
    exp = tmp_path / "exp.yaml"
    exp.write_text("name: t\nscenes: {seeds: [1, 2]}\nperception: [ours]\ntargets: [chair, bed]\n")

    def fake(m):
        return _fake_result(m) | {"absent_classes": ["bed"] if m.scene == "seed:1" else []}

    monkeypatch.setattr(runner, "run_one", fake)
    summary = run_experiment(exp, tmp_path / "out", progress=False)
    assert summary["absent_classes"] == {"seed:1": ["bed"]}
    err = capsys.readouterr().err
    assert err.count("has no bed") == 1 and "seed:1" in err


def test_the_precision_recall_plot_has_ticks_a_legend_and_no_hidden_points():
    import re

    from envs.runner import PLOT_COLOURS, precision_recall_svg

    points = [("oracle", 1.0, 1.0), ("ours", 1.0, 1.0), ("depth_only", 0.5, 0.6)]
    svg = precision_recall_svg(points)
    for tick in ("0.0", "0.2", "0.4", "0.6", "0.8", "1.0"):
        assert f">{tick}</text>" in svg
    assert "grounding recall" in svg and "grounding precision" in svg
    for model, r, p in points:
        assert f"{model}: precision {100 * p:.1f}%, recall {100 * r:.1f}%" in svg
    assert all(colour in svg for colour in PLOT_COLOURS[:3])
    # oracle and ours share a point: their markers (circle and square) sit apart
    circle = re.search(r'<circle cx="([\d.]+)" cy="([\d.]+)"', svg)
    square = re.search(r'<rect x="([\d.]+)" y="([\d.]+)" width="12.0"', svg)
    cx, cy = float(circle[1]), float(circle[2])
    sx, sy = float(square[1]) + 6, float(square[2]) + 6
    assert abs(cx - sx) >= 10 and abs(cy - sy) < 1


def test_an_experiments_style_model_set_and_thin_margin_reach_the_mission_and_its_key(tmp_path, monkeypatch):
    """``style`` dresses the scenes by seed, ``models`` is the checkpoint folder (and its bars)
    the mission reads, ``tight_margin`` its fallback; all are in the key, so a resumed run
    never mixes them."""
    import envs.mission

    folder = tmp_path / "set"
    folder.mkdir()
    for name in ("ours.pt", "refine3d.pt"):
        (folder / name).write_bytes((ASSETS / "models" / name).read_bytes())
    # its bars: the second look reads them even where the sweep grounds with no bar
    bars = {"mappings": {"refine3d": {"chosen": {"small": 0.9, "large": None, "large_size": None}}}}
    (folder / "min_confidence.json").write_text(json.dumps(bars))
    exp = tmp_path / "exp.yaml"
    exp.write_text(
        f"scenes: {{seeds: [1]}}\nperception: [ours]\nmin_confidence: 0\nstyle: shifted\nmodels: {folder}\n"
        "tight_margin: 0.02\nsecond_look: 0.6\nlook_back: false\n"
    )
    _, (mission,) = runner.load_experiment(exp)
    assert (mission.style, mission.models, mission.tight_margin) == ("shifted", str(folder), 0.02)
    assert mission.second_look == 0.6 and not mission.look_back and "look_back" not in mission.key
    keys = ("style=shifted", f"models={folder}", "tight_margin=0.02", "second_look=0.6")
    assert all(k in mission.key for k in keys)
    plain = runner.Mission("seed:1", "ours", "rrtconnect", ("chair",), "frontier", 0, 0.0)
    assert "style=home" in plain.key and "models=" not in plain.key  # the default dress, named
    classic = runner.Mission("seed:1", "ours", "rrtconnect", ("chair",), "frontier", 0, 0.0, style="classic")
    assert "style=" not in classic.key  # results from before styles existed keep their keys
    # the fallback and the second look are on by default, and named in the key so that no
    # result from before either matches
    assert "tight_margin=0.04" in plain.key and "second_look=0.5" in plain.key and "look_back" in plain.key
    exp.write_text("scenes: {seeds: [1]}\nperception: [ours]\ntight_margin: null\nsecond_look: null\n")
    _, (off,) = runner.load_experiment(exp)
    assert off.tight_margin is None and "tight_margin" not in off.key
    assert off.second_look is None and "second_look" not in off.key
    seen = {}

    class Stop(Exception):
        pass

    def fake_run_mission(scene, config, progress=True):
        seen.update(
            style=scene.config.style,
            models=config.models,
            tight=config.tight_margin,
            look=config.second_look,
            look_back=config.look_back,
        )
        raise Stop

    monkeypatch.setattr(envs.mission, "run_mission", fake_run_mission)
    with pytest.raises(RuntimeError, match="Stop"):
        runner.run_one(mission)
    assert seen == {"style": "shifted", "models": str(folder), "tight": 0.02, "look": 0.6, "look_back": False}


def test_a_missions_key_names_the_bar_it_reads_so_a_rechosen_bar_is_never_resumed(tmp_path):
    """Grounding at the set's bar, or a second look (which reads it whatever bar the mission
    grounds with), puts the digest of the set's bar for the mission's mapping in the key: a
    folder whose bars differ gives other keys, one whose bars are the same the same keys."""
    from envs.mission import confidence_bars

    def folder(name, bar):
        path = tmp_path / name
        path.mkdir()
        (path / "min_confidence.json").write_text(json.dumps({"mappings": {"refine3d": {"chosen": bar}}}))
        return str(path)

    same = folder("same", confidence_bars()["refine3d"].as_json())
    other = folder("other", {"small": 0.95, "large": 0.7, "large_size": 200})  # no class bars

    def bars(models=None, **kw):
        at = ("seed:1", "ours", "rrtconnect", ("chair",), "frontier", 0)
        mission = runner.Mission(*at, models=models, **kw)
        return next((p for p in mission.key.split("|") if p.startswith("bars=")), None)

    assert bars() is not None and bars(same) == bars() and bars(other) != bars()
    assert bars(min_confidence=0.0) == bars()  # the second look still reads the set's bar
    assert bars(min_confidence=0.0, second_look=None) is None  # nothing reads it
    assert bars(str(tmp_path / "missing")) == "bars=none"


def test_a_model_sets_bars_come_from_its_own_choose_confidence_file(tmp_path):
    from envs.mission import confidence_bars
    from nav.goals import ConfidenceBar

    assert confidence_bars(None) is confidence_bars(str(ASSETS / "models"))  # the shipped folder's
    bar = {"small": 0.8, "large": 0.5, "large_size": 200}
    (tmp_path / "min_confidence.json").write_text(
        json.dumps({"mappings": {"refine3d": {"chosen": bar}, "fused": {"chosen": {"small": 0.6}}}})
    )
    bars = confidence_bars(str(tmp_path))
    assert bars["refine3d"] == ConfidenceBar(0.8, 0.5, 200) == bars["refine3d_nolift"]
    assert bars["fused"] == ConfidenceBar(0.6) and "lifted" not in bars


def test_the_classic_set_ships_its_bars_for_every_mapping_its_models_use():
    """assets/models/classic is a model set a mission can run: every model of its experiments
    has its checkpoint and its mapping's bar there (``make choose-confidence-classic``), and
    its navigation table runs it on classic scenes; the shipped table runs home scenes with
    the shipped set."""
    from envs.mission import MissionConfig, confidence_bars

    classic = str(ASSETS / "models" / "classic")
    bars = confidence_bars(classic)
    assert {"lifted", "fused", "refine3d"} <= set(bars)
    for model in ("oracle", "ours", "depth_only", "rgbd_fusion"):
        assert MissionConfig(perception=model, models=classic).models == classic
    _, missions = runner.load_experiment(ASSETS / "experiments" / "multiroom.yaml")
    assert {(m.style, m.models) for m in missions} == {("classic", "assets/models/classic")}
    _, missions = runner.load_experiment(ASSETS / "experiments" / "multiroom_home.yaml")
    assert {(m.style, m.models) for m in missions} == {("home", None)}


def test_the_shipped_set_has_a_bar_for_every_mapping_and_says_where_each_was_chosen():
    """assets/models/min_confidence.json (``make choose-confidence``) serves every default
    mapping and every baseline's own fused bar, and names the sweep behind each entry."""
    from envs.mission import confidence_bars

    bars = confidence_bars()
    assert {"lifted", "fused", "refine3d", "refine3d_nolift"} <= set(bars)
    assert {f"fused:{m}" for m in ("depth_only", "rgbd_fusion", "ulr_only")} <= set(bars)
    assert bars["refine3d_nolift"] is bars["refine3d"]
    for folder in (ASSETS / "models", ASSETS / "models" / "classic"):
        chosen = json.loads((folder / "min_confidence.json").read_text())
        for mapping in chosen["mappings"]:  # the classic file names the per-model sweep once
            assert mapping in chosen["sources"] or (":" in mapping and "fused:MODEL" in chosen["sources"])


def test_a_fault_inside_a_mission_names_the_mission(monkeypatch):
    """Not reported as bad input: the sweep stops with the mission's key and the cause."""
    import envs.mission

    def broken(scene, config, progress=True):
        raise ValueError("path is empty")

    monkeypatch.setattr(envs.mission, "run_mission", broken)
    mission = runner.Mission("seed:1", "oracle", "rrtconnect", ("chair",), "frontier", 0, 0.0)
    with pytest.raises(RuntimeError, match=r"mission seed:1\|oracle\|.* failed: ValueError: path is empty"):
        runner.run_one(mission)


def test_a_failed_mission_is_recorded_and_the_sweep_goes_on(tmp_path, monkeypatch, capsys):
    """One fault does not stop a sweep: the other missions run and are summarised, the failed
    one is named with its cause in the summary and its markdown, `run` exits 1, and
    ``--resume`` runs it (and only it) again."""
    import envs.mission
    from envs.cli import main

    real = envs.mission.run_mission
    calls = []

    def flaky(scene, config, progress=True, explorer=None):
        calls.append((scene.config.num_rooms, config.perception))
        if config.perception == "depth_only" and not flaky.fixed:
            raise ValueError("path is empty")
        return real(scene, config, progress=progress)

    flaky.fixed = False
    monkeypatch.setattr(envs.mission, "run_mission", flaky)
    exp = tmp_path / "exp.yaml"
    exp.write_text("scenes: {presets: [lab]}\ntargets: [chair]\nperception: [oracle, depth_only]\n")
    out = tmp_path / "run"
    assert main(["run", str(exp), "--out", str(out)]) == 1
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary["models"]) == ["oracle"]
    (failure,) = summary["failed"]
    assert "|depth_only|" in failure["key"] and failure["error"] == "ValueError: path is empty"
    assert "1 missions failed" in (out / "summary.md").read_text()
    assert "1 missions failed" in (out / "report.html").read_text()
    assert "1 missions failed" in capsys.readouterr().err
    flaky.fixed, calls[:] = True, []
    assert main(["run", str(exp), "--out", str(out), "--resume"]) == 0
    assert [c[1] for c in calls] == ["depth_only"]
    summary = json.loads((out / "summary.json").read_text())
    assert sorted(summary["models"]) == ["depth_only", "oracle"] and summary["failed"] == []


def test_the_report_shows_spl_over_the_queries_begun_outside_a_goal_region():
    mission = runner.Mission("seed:1", "ours", "rrtconnect", ("chair",), "survey", 0)
    summary = summarize("s", [_fake_result(mission)])
    summary["models"]["ours"]["spl_started_outside"] = 0.5
    page = runner.experiment_html(summary)
    assert "<th>SPL, queries begun outside a goal region</th>" in page and "<td>50.0</td>" in page


def test_resume_refuses_results_of_a_checkpoint_retrained_since(tmp_path, monkeypatch):
    """A mission key names the model, not its weights: run.json records a digest of each
    model's checkpoint files, and a resume after one of them changed refuses, in one line,
    rather than mixing missions of the old and the new weights in one table."""
    import shutil

    folder = tmp_path / "set"
    folder.mkdir()
    shutil.copy(ASSETS / "models" / "depth_only.pt", folder / "depth_only.pt")
    bars = {"mappings": {"fused": {"chosen": {"small": 0.6}}}}
    (folder / "min_confidence.json").write_text(json.dumps(bars))
    exp = tmp_path / "exp.yaml"
    exp.write_text(
        f"name: t\nscenes: {{seeds: [1, 2]}}\nperception: [oracle, depth_only]\nmodels: {folder}\n"
    )
    monkeypatch.setattr(runner, "run_one", _fake_result)
    run_experiment(exp, tmp_path / "out", progress=False)
    recorded = json.loads((tmp_path / "out" / "run.json").read_text())["checkpoints"]
    assert set(recorded) == {f"{folder}|oracle", f"{folder}|depth_only"}
    run_experiment(exp, tmp_path / "out", resume=True, progress=False)  # the same weights: resumes
    shutil.copy(ASSETS / "models" / "classic" / "depth_only.pt", folder / "depth_only.pt")  # retrained
    with pytest.raises(ValueError, match="checkpoints of depth_only .* changed.*new --out"):
        run_experiment(exp, tmp_path / "out", resume=True, progress=False)
    assert json.loads((tmp_path / "out" / "run.json").read_text())["checkpoints"] == recorded  # untouched
    run_experiment(exp, tmp_path / "new", progress=False)  # a new folder runs on the new weights
    legacy = json.loads((tmp_path / "out" / "run.json").read_text())
    del legacy["checkpoints"]  # a run from before run.json recorded them: not checked
    (tmp_path / "out" / "run.json").write_text(json.dumps(legacy))
    run_experiment(exp, tmp_path / "out", resume=True, progress=False)
