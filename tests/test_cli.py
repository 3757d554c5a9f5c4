"""The privnav command line: files written, JSON printed, errors named."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from envs.cli import main


def test_scene_gen_writes_its_files(tmp_path, capsys):
    assert main(["scene", "gen", "--seed", "3", "--preset", "lab", "--out", str(tmp_path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["objects"]["chair"] == 2
    for name in ("scene.json", "scene.ply", "topdown.png"):
        assert (tmp_path / name).stat().st_size > 0
    from sim.scenes import Scene, generate_from_seed, preset

    text = (tmp_path / "scene.json").read_text()
    assert Scene.from_json(text).to_json() == text == generate_from_seed(preset("lab"), 3).to_json()


def test_scene_tour_writes_frames_and_a_contact_sheet(tmp_path, capsys):
    assert (
        main(
            [
                "scene",
                "tour",
                "--seed",
                "1",
                "--rooms",
                "2",
                "--out",
                str(tmp_path),
                "--frames",
                "4",
                "--json",
            ]
        )
        == 0
    )
    summary = json.loads(capsys.readouterr().out)
    assert summary["frames"] == 4 and summary["steps"] > 10
    sheet = Image.open(tmp_path / "contact_sheet.png")
    assert sheet.width > 600
    rgb = np.asarray(Image.open(tmp_path / "frames" / "rgb_000.png"))
    # the enlarged 16x12 image holds only 16x12 distinct blocks
    assert rgb.shape == (240, 320, 3)
    assert np.array_equal(rgb, np.repeat(np.repeat(rgb[::20, ::20], 20, 0), 20, 1))
    assert (tmp_path / "route.png").exists() and (tmp_path / "tour.json").exists()


def test_bench_sensors_prints_one_json_object():
    out = subprocess.run(
        [sys.executable, "-m", "envs.cli", "bench", "sensors", "--frames", "5", "--rounds", "2", "--json"],
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    result = json.loads(out.stdout)
    assert {"raw_fps", "observe_fps", "depth_pass_fps", "ratio"} <= result.keys()
    assert result["ratio"] == pytest.approx(result["observe_fps"] / result["raw_fps"], rel=0.01)


def test_bad_input_is_a_named_error(tmp_path, capsys):
    assert main(["scene", "gen", "--seed", "0", "--preset", "nope", "--out", str(tmp_path)]) == 2
    assert "unknown scene preset 'nope'" in capsys.readouterr().err
    bad = tmp_path / "bad.yaml"
    bad.write_text("num_rooms: 3\nwals: 2\n")
    assert main(["scene", "gen", "--seed", "0", "--config", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "wals" in capsys.readouterr().err
    assert main(["scene", "gen", "--seed", "0", "--rooms", "9", "--out", str(tmp_path / "o")]) == 2
    assert "num_rooms" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()  # nothing half-written


def test_data_train_eval_round_trip(tmp_path, capsys):
    """data gen -> train2d -> export2d -> eval2d through the command line."""
    data, run = tmp_path / "data", tmp_path / "run"
    assert (
        main(
            [
                "data",
                "gen",
                "--seeds",
                "600-601",
                "--frames-per-scene",
                "2",
                "--split",
                "train",
                "--out",
                str(data),
                "--json",
            ]
        )
        == 0
    )
    assert json.loads(capsys.readouterr().out)["frames"] == 4
    assert (
        main(
            [
                "train2d",
                "--model",
                "ours",
                "--data",
                str(data),
                "--out",
                str(run),
                "--epochs",
                "1",
                "--batch-size",
                "2",
                "--json",
            ]
        )
        == 0
    )
    capsys.readouterr()
    assert main(["export2d", "--run", str(run), "--out", str(tmp_path / "m.pt")]) == 0
    # inference needs no privileged field: evaluate on a dataset written without it
    public = tmp_path / "public"
    assert (
        main(
            [
                "data",
                "gen",
                "--seeds",
                "602",
                "--frames-per-scene",
                "4",
                "--split",
                "test",
                "--public",
                "--out",
                str(public),
            ]
        )
        == 0
    )
    assert (
        main(
            [
                "eval2d",
                "--model",
                str(tmp_path / "m.pt"),
                "--data",
                str(public),
                "--out",
                str(tmp_path / "ev"),
                "--json",
            ]
        )
        == 0
    )
    result = json.loads(capsys.readouterr().out)
    assert {"miou", "macc", "per_class_iou", "frames"} <= result.keys() and result["frames"] == 4
    assert result["privacy_preserving"] is True
    assert (tmp_path / "ev" / "confusion.png").exists() and (tmp_path / "ev" / "examples.png").exists()
    assert main(["eval2d", "--model", "oracle", "--data", str(data), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["miou"] == 1.0


def test_bench_perception_prints_json(capsys):
    assert main(["bench", "perception", "--frames", "3", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["reference_ms"] > 0
    variants = result["variants"]
    assert set(variants) == {"torch_stride1", "torch_stride3", "onnx_stride1", "onnx_stride3"}
    for v in variants.values():  # every ratio is to the yardstick timed in the same rounds
        assert v["ms_per_frame"] > 0
        assert v["ratio"] == pytest.approx(v["ms_per_frame"] / result["reference_ms"], rel=0.02)


def test_the_benchmark_yardstick_is_the_full_ours_whatever_ships():
    """The unit every benchmark ratio is in: the full ``ours`` architecture with seeded random
    weights, never the shipped checkpoint (whose architecture may change)."""
    from perception.evaluate import _reference_net
    from perception.models import build

    def count(m):
        return sum(p.numel() for p in m.parameters())

    a, b = _reference_net(), _reference_net()
    assert count(a) == count(build("ours", separable=False)) != count(build("ours", separable=True))
    assert all((x == y).all() for x, y in zip(a.state_dict().values(), b.state_dict().values(), strict=True))


def test_bench_perception_times_the_separable_variant_in_the_same_rounds(capsys, monkeypatch, tmp_path):
    monkeypatch.setenv("PRIVNAV_CACHE", str(tmp_path))  # the variant's export: not the user's cache
    assert main(["bench", "perception", "--frames", "2", "--separable", "--json"]) == 0
    variants = json.loads(capsys.readouterr().out)["variants"]
    plain = {"torch_stride1", "torch_stride3", "onnx_stride1", "onnx_stride3"}
    assert set(variants) == plain | {f"separable_{v}" for v in plain}
    assert main(["bench", "perception", "--model", "depth_only", "--separable"]) == 2
    assert "only ours has the separable variant" in capsys.readouterr().err


def test_unknown_model_is_named(tmp_path, capsys):
    assert main(["eval2d", "--model", "nope", "--data", str(tmp_path)]) == 2
    assert "unknown model 'nope'" in capsys.readouterr().err


def _options(parser, path=("privnav",)):
    """(command path, action) for every option and positional of every (sub)parser."""
    import argparse

    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, child in action.choices.items():
                yield from _options(child, (*path, name))
        elif not isinstance(action, argparse._HelpAction):
            yield " ".join(path), action


def test_every_option_has_help_that_states_its_default():
    """--help documents every option: a help line, and the default unless it is required,
    a positional, or an on/off flag (off unless given)."""
    import argparse

    from envs.cli import build_parser
    from envs.cli.common import HelpFormatter

    options = list(_options(build_parser()))
    commands = {command for command, _ in options}
    assert {"privnav scene gen", "privnav episodes gen", "privnav bench env", "privnav run"} <= commands
    assert len(commands) == 35  # every leaf command; a new one raises this count
    for command, action in options:
        name = "/".join(action.option_strings) or action.dest
        assert action.help and action.help.strip(), f"{command} {name}: no help"
        if action.required or not action.option_strings or isinstance(action, argparse._StoreTrueAction):
            continue
        shown = HelpFormatter("privnav")._get_help_string(action)
        assert "default" in shown, f"{command} {name}: help shows no default: {shown!r}"


def test_help_shows_defaults(capsys):
    with pytest.raises(SystemExit):
        main(["navigate", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "(default: chair,sofa,table,door)" in out
    assert "scene seed for --preset (default: 0)" in out
    assert "--mapping {fused,lifted,refine3d,refine3d_nolift}" in out
    assert "(default: refine3d for ours, lifted for oracle, else fused)" in out


def test_the_loop_runs_one_backend_by_default_and_eval2d_scores_torch():
    """navigate, demo, bench mission, run's experiments and MissionConfig share one default
    backend; eval2d's is eager torch (Table I scores the model, not a runtime)."""
    from envs.cli import build_parser
    from envs.cli.common import BACKENDS, LOOP_BACKEND
    from envs.mission import MissionConfig
    from envs.runner import Mission

    options = _options(build_parser())  # the renderers' --backend (mujoco, pyrender) left out
    defaults = {command: a.default for command, a in options if a.dest == "backend" and a.choices == BACKENDS}
    assert defaults.pop("privnav eval2d") == "torch"
    assert {"privnav navigate", "privnav demo", "privnav bench mission"} <= set(defaults)
    assert set(defaults.values()) == {LOOP_BACKEND} == {MissionConfig().backend, Mission.backend}


def test_the_cli_lists_without_torch_are_the_libraries_lists():
    """The CLI keeps the mappings and backends in its own module (so --help imports no torch):
    they must be the ones perception runs."""
    from envs.cli import common
    from perception.evaluate3d import MAPPINGS
    from perception.models.backend import BACKENDS

    assert common.MAPPINGS == MAPPINGS and common.BACKENDS == BACKENDS
