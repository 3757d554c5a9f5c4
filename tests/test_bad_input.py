"""Bad input: exit 2 with one line naming the problem, before any work, no traceback and no
file changed (or ``ValueError`` / ``TypeError`` from the Python API). Each case can fail: its
message is matched, and a case that got past validation would run work and exit 0."""

from __future__ import annotations

import gzip
import json
import math
import re
import shutil
from pathlib import Path

import gymnasium as gym
import pytest

from envs.cli import main

MODELS = Path(__file__).resolve().parents[1] / "assets" / "models"
TWO_D = "expected a 2D segmentation checkpoint"
#: the files whose name is not their key (a dot in a key would be read by str.format)
FILE_NAMES = {
    "ckpt_text": "ckpt_text.pt",
    "ckpt_10k": "ckpt_10k.pt",
    "ckpt_1m": "ckpt_1m.pt",
    "ckpt_3d": "ckpt_3d.pt",
    "ckpt_empty": "ckpt_empty.pt",
    "trunc_gz": "trunc.json.gz",
    "list_gz": "list.json.gz",
    "plain_json": "plain.json",
}


@pytest.fixture(scope="module")
def checkpoint_bytes():
    return (MODELS / "ours.pt").read_bytes(), (MODELS / "refine3d.pt").read_bytes()


@pytest.fixture
def files(tmp_path, checkpoint_bytes):
    """Every bad (and the few good) input files the cases name, written afresh per case."""
    import torch

    from envs.episodes import FORMAT

    ours, refine3d = checkpoint_bytes
    f = {name: tmp_path / name for name in ("afile", "folder", "run2d", "run3d", "old_run", "binary_run")}
    f["afile"].write_text("I am a file\n")
    for d in ("folder", "run2d", "run3d", "old_run", "binary_run"):
        f[d].mkdir()
    texts = {
        "bad_yaml": "num_rooms: [2,\n",
        "list_yaml": "- num_rooms: 2\n",
        "not_json": "not json\n",
        "exp": "name: t\nscenes: {presets: [lab]}\nperception: [oracle]\n",
        "typo_exp": "name: t\nscenes: {presets: [lab]}\nperception: [oracle, ourz]\n",
        "bare_targets_exp": "scenes: {presets: [lab]}\ntargets: chair\n",
        "neg_seed_exp": "scenes: {seeds: [-1]}\n",
        "preset_exp": "scenes: {presets: [nope]}\n",
        "exploration_exp": "scenes: {presets: [lab]}\nexploration: wander\n",
        "plan_seed_exp": "scenes: {presets: [lab]}\nplan_seed: -1\n",
        "key_exp": "scenes: {presets: [lab]}\ntargts: [chair]\n",
        "scenes_list_exp": "scenes: [1, 2]\n",
        "style_exp": "scenes: {presets: [lab]}\nstyle: gothic\n",
        "models_exp": "scenes: {presets: [lab]}\nmodels: nowhere/models\n",
        "tight_exp": "scenes: {presets: [lab]}\ntight_margin: 1\n",
        "look_exp": "scenes: {presets: [lab]}\nsecond_look: yes\n",
        "look_back_exp": "scenes: {presets: [lab]}\nlook_back: 1\n",
        "go_again_exp": "scenes: {presets: [lab]}\ngo_again: yes please\n",
        "bool_bar_exp": "scenes: {presets: [lab]}\nmin_confidence: true\n",
        "twice_seed_exp": "scenes: {seeds: [5, 5]}\n",
        "twice_model_exp": "scenes: {presets: [lab]}\nperception: [ours, ours]\n",
        "twice_noise_exp": "scenes: {presets: [lab]}\ndepth_noise: [false, false]\n",
        "twice_target_exp": "scenes: {presets: [lab]}\ntargets: [chair, chair]\n",
        "queries_only": '{"per_class": {}}\n',
        "bad_row_summary": json.dumps({"name": "s", "missions": 0, "models": {"ours": 3}}),
        "summary": json.dumps({"name": "s", "missions": 0, "models": {}}),
        "records": '{"a": 1}\n',
        "ckpt_text": "hello world\n",
        "plain_json": "{}",
        "agent_key": "scenes: {seeds: 4}\nenvs: {}\n",
        "agent_fixed": "scenes: {seeds: 4}\nenv: {scene_seed: 3}\n",
        "agent_env": "scenes: {seeds: 4}\nenv: {depth_format: png}\n",
        "agent_rooms": "scenes: {seeds: 1-3, rooms: 1}\n",
        "agent_ppo": "scenes: {seeds: 4}\nppo: {n_step: 64}\n",
        "agent_noscenes": "env: {max_steps: 10}\n",
        "agent_ok": "scenes: {seeds: 4}\n",
        "agent_env_list": "scenes: {seeds: 4}\nenv: [1, 2]\n",
        "agent_ppo_list": "scenes: {seeds: 4}\nppo: [1]\n",
        "agent_size": "scenes: {seeds: 4}\nenv: {depth_size: 5}\n",
        "agent_targets": "scenes: {seeds: 4}\nenv: {targets: chair}\n",
        "agent_rooms_str": "scenes: {seeds: 1-3, rooms: '1-2'}\n",
        "agent_continuous": "scenes: {seeds: 4}\nenv: {continuous: true}\n",
        "agent_batch": "scenes: {seeds: 4}\nn_envs: 1\nppo: {batch_size: 1}\n",
    }
    for name, text in texts.items():
        f[name] = tmp_path / FILE_NAMES.get(name, name)
        f[name].write_text(text)
    f["nobars_exp"] = tmp_path / "nobars_exp.yaml"  # a set without its bars, read by grounding
    f["nobars_exp"].write_text(f"scenes: {{presets: [lab]}}\nmodels: {tmp_path / 'set_nobars'}\n")
    f["text_exp"] = tmp_path / "text_exp.yaml"
    f["text_exp"].write_text(f"scenes: {{presets: [lab]}}\nperception: [{f['ckpt_text']}]\n")
    for name, data in {
        "ckpt_10k": ours[:10_000],
        "ckpt_1m": ours[:1_000_000],
        "ckpt_3d": refine3d,
        "ckpt_empty": b"",
        "binary": bytes(range(256)) * 4,
        "trunc_gz": gzip.compress(json.dumps({"episodes": [{"a": i} for i in range(500)]}).encode())[:300],
        "list_gz": gzip.compress(b"[1, 2]"),
    }.items():
        f[name] = tmp_path / FILE_NAMES.get(name, name)
        f[name].write_bytes(data)
    f["dataset"] = tmp_path / "dataset"  # a readable dataset of no frames
    f["dataset"].mkdir()
    from perception.datasets import FORMAT_VERSION

    manifest = {"format": FORMAT_VERSION, "split": "t", "seeds": [], "frames_per_scene": 1}
    manifest |= {"privileged": False, "settings": {}, "shards": []}
    (f["dataset"] / "manifest.json").write_text(json.dumps(manifest))
    f["ckpt_list"] = tmp_path / "ckpt_list.pt"
    torch.save([1, 2, 3], f["ckpt_list"])
    shutil.copyfile(f["ckpt_3d"], f["run2d"] / "last.pt")  # a 3D run where a 2D one is asked for
    (f["run3d"] / "last.pt").write_bytes(ours)
    (f["old_run"] / "results.jsonl").write_text('{"key": "a finished mission"}\n')
    (f["binary_run"] / "results.jsonl").write_bytes(bytes(range(256)))
    # model sets (--models): without confidence bars, with a broken bars file, with no bar for
    # the refined mapping
    bars = {"mappings": {"fused": {"chosen": {"small": 0.5, "large": None, "large_size": None}}}}
    f["set_damaged"] = tmp_path / "set_damaged"  # bars fine, its 2D checkpoint cut short
    f["set_damaged"].mkdir()
    (f["set_damaged"] / "ours.pt").write_bytes(ours[: len(ours) // 2])
    (f["set_damaged"] / "refine3d.pt").write_bytes(refine3d)
    shutil.copyfile(
        Path(__file__).parents[1] / "assets" / "models" / "min_confidence.json",
        f["set_damaged"] / "min_confidence.json",
    )
    for name, text in {"set_nobars": None, "set_badbars": "{", "set_fusedbars": json.dumps(bars)}.items():
        f[name] = tmp_path / name
        f[name].mkdir()
        (f[name] / "ours.pt").write_bytes(ours)
        (f[name] / "refine3d.pt").write_bytes(refine3d)
        if text is not None:
            (f[name] / "min_confidence.json").write_text(text)
    episode = {
        "episode_id": "0",
        "scene_seed": 1,
        "start_position": [0.0, 0.0],
        "start_rotation": 0.0,
        "object_category": "chair",
    }
    for name, changed in {
        "episodes": {},
        "eps_seed": {"scene_seed": "abc"},
        "eps_start": {"start_position": [0.0, "x"]},
        "eps_yaw": {"start_rotation": None},
        "eps_class": {"object_category": "chiar"},
    }.items():
        f[name] = tmp_path / f"{name}.json.gz"
        episodes = [{**episode, **changed}]
        f[name].write_bytes(gzip.compress(json.dumps({"format": FORMAT, "episodes": episodes}).encode()))
    return f


def _run(argv):
    """``main``'s exit status; argparse refuses a flag's value with SystemExit before main's
    own handler runs."""
    try:
        return main(argv)
    except SystemExit as e:
        return e.code


def _scene(*extra):
    return ["scene", "gen", "--seed", "1", "--out", "{tmp}/s", *extra]


def _nav(*extra):
    return ["navigate", "--preset", "lab", *extra]


def _eval2d(model, *extra):
    return ["eval2d", "--model", model, "--data", "{tmp}/nodata", *extra]


def _run_exp(exp, *extra):
    return ["run", exp, "--out", "{tmp}/r", *extra]


def _train(config, *extra):
    return ["train-agent", "--env-config", config, "--steps", "64", "--out", "{tmp}/agent", *extra]


CASES = [
    # scene
    (_scene("--config", "{bad_yaml}"), "not valid YAML"),
    (_scene("--config", "{list_yaml}"), "must hold a mapping"),
    (_scene("--config", "{tmp}/none.yaml"), "--config: no such file"),
    (_scene("--rooms", "0"), r"num_rooms: must be an integer in 1\.\.6, got 0"),
    (_scene("--preset", "nope"), "unknown scene preset 'nope'"),
    (["scene", "gen", "--seed", "-1", "--out", "{tmp}/s"], "--seed: must be >= 0, got -1"),
    (["scene", "gen", "--seed", "abc", "--out", "{tmp}/s"], "--seed: expected an integer >= 0, got 'abc'"),
    (["scene", "gen", "--out", "{tmp}/s"], "required: --seed"),
    (["scene", "gen", "--seed", "1", "--out", "{afile}"], "--out .*afile is an existing file"),
    (["scene", "tour", "--seed", "1", "--out", "{tmp}/t", "--frames", "0"], "--frames: must be >= 1"),
    (["scene", "tour", "--seed", "1", "--out", "{afile}"], "is an existing file"),
    (
        ["scene", "tour", "--seed", "1", "--out", "{tmp}/t", "--backend", "vulkan"],
        "--backend: invalid choice",
    ),
    (["bench", "sensors", "--rounds", "0"], "--rounds: must be >= 1"),
    # data
    (["data", "gen", "--seeds", "x", "--split", "t", "--out", "{tmp}/d"], "--seeds: expected 'A-B'"),
    (
        ["data", "gen", "--seeds", "1", "--split", "t", "--out", "{tmp}/d", "--frames-per-scene", "0"],
        "must be >= 1",
    ),
    (["data", "gen", "--seeds", "1", "--split", "t", "--out", "{afile}"], "is an existing file"),
    (["data", "gen", "--seeds", "1", "--split", "t", "--out", "{tmp}/d", "--style", "gothic"], "--style"),
    (["scene", "gen", "--seed", "1", "--out", "{tmp}/s", "--style", "gothic"], "--style"),
    (["data", "colour-cue", "--train", "{tmp}/nodir", "--test", "{tmp}/nodir"], "no dataset manifest"),
    (["data", "colour-cue", "--train", "{folder}", "--test", "{folder}", "--bins", "1"], "--bins: must"),
    (
        ["data", "scannet", "--scenes", "{tmp}/nodir", "--split", "t", "--out", "{tmp}/d"],
        "ScanNet scene folder",
    ),
    (
        ["data", "scannet", "--scenes", "x", "--split", "t", "--out", "{tmp}/d", "--every", "0"],
        "--every: must",
    ),
    (
        ["data", "lift", "--seeds", "1", "--model2d", "ourz", "--cache", "{tmp}/c"],
        "--model2d: unknown model 'ourz'",
    ),
    (["data", "lift", "--seeds", "1", "--model2d", "rgbd_hr", "--cache", "{tmp}/c"], "high-resolution RGB"),
    (["data", "lift", "--seeds", "1", "--cache", "{afile}"], "--cache .*is an existing file"),
    # 2D perception
    (
        ["train2d", "--model", "ours", "--data", "{tmp}/d", "--out", "{tmp}/o", "--epochs", "0"],
        "--epochs: must",
    ),
    (["train2d", "--model", "ours", "--data", "{tmp}/d", "--out", "{tmp}/o", "--lr", "-1"], "--lr: must be"),
    (["train2d", "--model", "ourz", "--data", "{tmp}/d", "--out", "{tmp}/o"], "'ourz' is not trainable"),
    (
        ["train2d", "--model", "ours", "--data", "{tmp}/d", "--out", "{tmp}/o", "--depth-noise", "1.5"],
        r"--depth-noise: must be in \[0, 1\], got 1.5",
    ),
    (
        ["train2d", "--model", "ours", "--data", "{tmp}/d", "--out", "{tmp}/o", "--class-balance", "nan"],
        r"--class-balance: must be in \[0, 1\], got nan",
    ),
    (
        ["train2d", "--model", "ours", "--data", "{tmp}/d", "--out", "{tmp}/o", "--class-balance", "x"],
        "--class-balance: expected a number in",
    ),
    (
        ["train2d", "--model", "ours", "--data", "{tmp}/d", "--out", "{tmp}/o", "--ss-weight", "0"],
        "--ss-weight: must be a finite number > 0",
    ),
    (["train2d", "--model", "ours", "--data", "{tmp}/nodata", "--out", "{tmp}/o"], "no dataset manifest"),
    (["report2d", "--data", "{tmp}/nodata", "--out", "{tmp}/t.md"], "no dataset manifest"),
    (
        ["report2d", "--data", "{dataset}", "--out", "{tmp}/t.md", "--zero-shot", "{tmp}/nodata"],
        "no dataset manifest",
    ),
    (
        ["report2d", "--data", "{dataset}", "--out", "{tmp}/t.md", "--models", "{folder}"],
        "--models: .* has no",
    ),
    (["train2d", "--model", "ours", "--data", "{tmp}/d", "--out", "{afile}"], "is an existing file"),
    (_eval2d("{ckpt_10k}"), f"a truncated or damaged torch file \\(10,000 bytes\\); {TWO_D}"),
    (_eval2d("{ckpt_1m}"), f"a truncated or damaged torch file \\(1,000,000 bytes\\); {TWO_D}"),
    (_eval2d("{ckpt_text}"), f"is a text file \\(12 bytes\\); {TWO_D}"),
    (_eval2d("{ckpt_3d}"), f"is a 3D refinement checkpoint .*; {TWO_D}"),
    (_eval2d("{ckpt_list}"), f"a torch file holding a list; {TWO_D}"),
    (_eval2d("{ckpt_empty}"), f"is an empty file; {TWO_D}"),
    (_eval2d("{binary}"), f"a binary file that is not a torch checkpoint .*; {TWO_D}"),
    (_eval2d("ourz"), "--model: unknown model 'ourz'"),
    (_eval2d("ours", "--max-frames", "-1"), "--max-frames: must be >= 0, got -1"),
    (_eval2d("ours", "--out", "{afile}"), "--out .* is an existing file"),
    (_eval2d("ours"), "no dataset manifest"),
    (_eval2d("ours", "--colour", "blue"), "--colour: invalid choice: 'blue'"),
    (["curves2d", "--runs", "{tmp}/norun", "--out", "{tmp}/c.png"], "norun: no train2d log.csv there"),
    (["curves2d", "--runs", "{tmp}/norun", "--out", "{tmp}/c.txt"], "--out .*c.txt: give a .png file"),
    (["export2d", "--run", "{run2d}", "--out", "{tmp}/x.pt"], f"is a 3D refinement checkpoint .*; {TWO_D}"),
    (
        ["export3d", "--run", "{run3d}", "--out", "{tmp}/x.pt"],
        "a 2D segmentation .*; expected a 3D refinement",
    ),
    (["export3d", "--run", "{tmp}/norun", "--out", "{tmp}/x.pt"], "no checkpoint at .*last.pt"),
    (["bench", "perception", "--frames", "0"], "--frames: must be >= 1"),
    # 3D mapping
    (["eval3d", "--model", "ours", "--scenes", "x"], "--scenes: expected 'A-B'"),
    (["stage-confusion", "--class", "sofaa", "--scenes", "0"], "unknown class 'sofaa'"),
    (["stage-confusion", "--class", "sofa", "--scenes", "0-"], "--scenes: expected 'A-B'"),
    (["eval3d", "--model", "{ckpt_text}", "--scenes", "1"], f"is a text file .*; {TWO_D}"),
    (["eval3d", "--model", "ours", "--scenes", "1", "--mapping", "best"], "--mapping: invalid choice"),
    (["map3d", "--seed", "-1", "--out", "{tmp}/m"], "--seed: must be >= 0"),
    (["map3d", "--seed", "1", "--model", "{ckpt_3d}", "--out", "{tmp}/m"], "3D refinement checkpoint"),
    (["map3d", "--seed", "1", "--out", "{afile}"], "is an existing file"),
    (["report3d", "--scenes", "5-2", "--out", "{tmp}/r.md"], "--scenes: expected 'A-B'"),
    (
        ["report3d", "--scenes", "2000-2001", "--out", "{tmp}/r.md", "--models", "{folder}"],
        "--models: .* has no",
    ),
    (["train3d", "--train-seeds", "x", "--out", "{tmp}/t"], "--train-seeds: expected 'A-B'"),
    (["train3d", "--train-seeds", "1-3", "--val-seeds", "x", "--out", "{tmp}/t"], "--val-seeds: expected"),
    (["train3d", "--train-seeds", "1-3", "--out", "{tmp}/t", "--epochs", "0"], "--epochs: must be >= 1"),
    (
        ["train3d", "--train-seeds", "1-3", "--out", "{tmp}/t", "--model2d", "oracle"],
        "--model2d: unknown model",
    ),
    (["train3d", "--train-seeds", "1-3", "--out", "{afile}"], "is an existing file"),
    # navigation
    (["navigate", "--scene-seed", "-1"], "--scene-seed: must be >= 0"),
    (["navigate", "--scene-seed", "1", "--preset", "lab"], "exactly one of --scene-seed S or --preset"),
    (["navigate"], "exactly one of --scene-seed S or --preset"),
    (["navigate", "--preset", "nope"], "unknown scene preset 'nope'"),
    (["navigate", "--preset", "privacy"], "preset privacy is dressed 'classic'.*ask for style classic"),
    (_nav("--seed", "-1"), "--seed: must be >= 0, got -1"),
    (_nav("--plan-seed", "-1"), "--plan-seed: must be >= 0"),
    (_nav("--targets", "chiar"), "--targets: unknown class 'chiar'"),
    (_nav("--targets", ","), "--targets: give at least one class"),
    (_nav("--planner", "nope"), "planner must be one of .*got 'nope'"),
    (_nav("--min-confidence", "2"), r"min_confidence must be in \[0, 1\], got 2"),
    (_nav("--exploration", "wander"), "--exploration: invalid choice: 'wander'"),
    (_nav("--style", "gothic"), "--style: invalid choice: 'gothic'"),
    (_nav("--tight-margin", "0.6"), r"--tight-margin: must be in \[0, 0.5\] m or off, got 0.6"),
    (_nav("--tight-margin", "wide"), "--tight-margin: expected metres in .* or off, got 'wide'"),
    (_nav("--second-look", "2"), r"--second-look: must be in \[0, 1\] or off, got 2"),
    (_nav("--second-look", "often"), "--second-look: expected a confidence in .* or off, got 'often'"),
    (_nav("--models", "{folder}"), "--models: .*folder has no ours.pt, refine3d.pt"),
    (_nav("--models", "{set_nobars}"), "set_nobars has no min_confidence.json"),
    (_nav("--models", "{set_nobars}", "--min-confidence", "0"), "second look reads the set's own bar.*off"),
    (_nav("--models", "{set_badbars}"), "min_confidence.json is not a choose-confidence result"),
    (_nav("--models", "{set_fusedbars}"), "has no confidence bar for the refine3d mapping"),
    (_nav("--models", "{set_damaged}"), "set_damaged/ours.pt is .*; expected a 2D segmentation checkpoint"),
    (_nav("--perception", "ourz"), "unknown model 'ourz'"),
    (_nav("--perception", "{ckpt_10k}"), f"truncated or damaged torch file .*; {TWO_D}"),
    (_nav("--perception", "{ckpt_1m}"), f"truncated or damaged torch file .*; {TWO_D}"),
    (_nav("--perception", "{ckpt_text}"), f"is a text file .*; {TWO_D}"),
    (_nav("--perception", "{ckpt_3d}"), f"is a 3D refinement checkpoint .*; {TWO_D}"),
    (_nav("--out", "{afile}"), "is an existing file"),
    (["demo", "--out", "{afile}"], "is an existing file"),
    (["demo", "--perception", "ourz"], "unknown model 'ourz'"),
    (["demo", "--perception", "{ckpt_3d}"], f"is a 3D refinement checkpoint .*; {TWO_D}"),
    (["bench", "planner", "--pairs", "0"], "--pairs: must be >= 1"),
    # episodes and agents
    (["episodes", "gen", "--scene-seeds", "x", "--out", "{tmp}/e.json.gz"], "--scene-seeds: expected 'A-B'"),
    (
        ["episodes", "gen", "--scene-seeds", "1", "--per-scene", "0", "--out", "{tmp}/e.json.gz"],
        "--per-scene: must",
    ),
    (
        ["episodes", "gen", "--scene-seeds", "1", "--targets", "chiar", "--out", "{tmp}/e.json.gz"],
        "--targets: unknown",
    ),
    (["episodes", "gen", "--scene-seeds", "1", "--out", "{folder}"], "--out .* is a folder"),
    (["eval-agent", "--episodes", "{trunc_gz}"], "a truncated gzip file; expected a whole episode file"),
    (["eval-agent", "--episodes", "{list_gz}"], "holds a JSON list; expected an episode file"),
    (["eval-agent", "--episodes", "{plain_json}"], "not a gzip JSON episode file"),
    (["eval-agent", "--episodes", "{tmp}/none.json.gz"], "no episode file at"),
    (["eval-agent", "--episodes", "{episodes}", "--max-steps", "0"], "--max-steps: must be >= 1"),
    (["eval-agent", "--episodes", "{episodes}", "--limit", "-1"], "--limit: must be >= 0"),
    (["eval-agent", "--episodes", "{episodes}", "--perception", "{ckpt_text}"], f"text file .*; {TWO_D}"),
    (["eval-agent", "--episodes", "{episodes}", "--agent", "clever"], "--agent: expected modular"),
    (["eval-agent", "--episodes", "{episodes}", "--agent", "sb3:{folder}"], "no model.zip and config.yaml"),
    (
        ["episodes", "gen", "--scene-seeds", "1", "--max-geodesic", "0.5", "--out", "{tmp}/e.json.gz"],
        r"max_geodesic must be in \(1.0, 30.0\] m",
    ),
    (["episodes", "gen", "--scene-seeds", "1-3", "--rooms", "1", "--out", "{tmp}/e.gz"], "--rooms 1: none"),
    (_train("{tmp}/none.yaml"), "no agent config at"),
    (_train("{bad_yaml}"), "not YAML"),
    (_train("{agent_key}"), r"unknown keys \['envs'\]"),
    (_train("{agent_fixed}"), r"env: \['scene_seed'\] are set by the recipe"),
    (_train("{agent_env}"), "env: depth_format must be one of float, uint8"),
    (_train("{agent_rooms}"), r"scenes: no seed with \[1\] rooms"),
    (_train("{agent_ppo}"), r"ppo: unknown arguments \['n_step'\]"),
    (_train("{agent_noscenes}"), "scenes: give seeds"),
    (_train("{agent_noscenes}", "--steps", "0"), "--steps: must be >= 1"),
    (_train("{agent_ok}", "--resume"), "--resume: no checkpoint in"),
    (_train("{agent_env_list}"), "env: expected a mapping of keyword arguments"),
    (_train("{agent_ppo_list}"), "ppo: expected a mapping of keyword arguments"),
    (_train("{agent_size}"), "env: depth_size: expected a list, got 5"),
    (_train("{agent_targets}"), "env: targets: expected a list, got 'chair'"),
    (_train("{agent_rooms_str}"), "scenes: rooms: expected a room count or a list of them"),
    (_train("{agent_continuous}"), "env: continuous: the agents act in the discrete actions only"),
    (_train("{agent_batch}"), "PPO refuses this run"),
    (["eval-agent", "--episodes", "{eps_seed}"], "episode '0': scene_seed must be a non-negative integer"),
    (["eval-agent", "--episodes", "{eps_start}"], r"episode '0': start_position must be \[x, y\]"),
    (["eval-agent", "--episodes", "{eps_yaw}"], "episode '0': start_rotation must be a finite yaw"),
    (["eval-agent", "--episodes", "{eps_class}"], "episode '0': object_category: unknown class 'chiar'"),
    (["eval-agent", "--episodes", "{episodes}", "--agent", "sb3:"], "expected modular, random or sb3"),
    (["bench", "env", "--steps", "1"], "--steps: must be >= 2"),
    # privacy audit
    (["privacy-audit", "--frames", "0"], "--frames: must be >= 1"),
    (["privacy-audit", "--seed", "-1"], "--seed: must be >= 0"),
    (["privacy-audit", "--out", "{afile}"], "is an existing file"),
    (["privacy-audit", "--resolutions", "16x"], "--resolutions: '16x' is not WIDTHxHEIGHT"),
    (["privacy-audit", "--resolutions", "0x12"], "--resolutions: 0x12 must be at least 1x1"),
    (["privacy-audit", "--resolutions", "16x12,1280x960"], "1280x960 is above the 640x480 render"),
    (["privacy-audit", "--resolutions", "16x12,32x24,16x12"], "16x12 is listed twice"),
    (["privacy-audit", "--attacker", "{afile}"], "is not a privacy attacker checkpoint"),
    (["privacy-audit", "--attacker", "{tmp}/none.pt"], "no attacker checkpoint at"),
    (["privacy-audit", "--attacker", str(MODELS / "attacker_64x48.pt")], "give a 16x12 attacker too"),
    (["train-attacker", "--resolutions", "16x12,x"], "--resolutions: 'x' is not WIDTHxHEIGHT"),
    (["train-attacker", "--train-seeds", "0-9"], "0 is the audit's scene"),
    (["train-attacker", "--steps", "0"], "--steps: must be >= 1"),
    (["train-attacker", "--out", "{afile}"], "is an existing file"),
    # runs
    (_run_exp("{bad_yaml}"), "not valid YAML"),
    (_run_exp("{tmp}/none.yaml"), "no experiment file at"),
    (["run", "{exp}", "--out", "{afile}"], "is an existing file"),
    (_run_exp("{exp}", "--workers", "0"), "--workers: must be >= 1"),
    (_run_exp("{exp}", "--workers", "-3"), "--workers: must be >= 1"),
    (_run_exp("{exp}", "--executor", "slurm"), "--executor: invalid choice"),
    (_run_exp("{typo_exp}"), "unknown model 'ourz'"),
    (_run_exp("{text_exp}"), f"is a text file .*; {TWO_D}"),
    (_run_exp("{bare_targets_exp}"), "targets must be a list of str values, got 'chair'"),
    (_run_exp("{neg_seed_exp}"), r"seeds must be non-negative integers, got \[-1\]"),
    (_run_exp("{preset_exp}"), "scenes: unknown scene preset 'nope'"),
    (_run_exp("{exploration_exp}"), "exploration must be one of frontier, survey, got 'wander'"),
    (_run_exp("{plan_seed_exp}"), "plan_seed must be a non-negative integer, got -1"),
    (_run_exp("{key_exp}"), r"unknown keys \['targts'\]"),
    (_run_exp("{scenes_list_exp}"), "scenes must be a mapping"),
    (_run_exp("{style_exp}"), "style must be one of classic, home, shifted, got 'gothic'"),
    (_run_exp("{models_exp}"), "models must be a checkpoint folder, got 'nowhere/models'"),
    (_run_exp("{tight_exp}"), r"tight_margin must be a number in \[0, 0.5\] m, got 1"),
    (_run_exp("{look_exp}"), r"second_look must be a number in \[0, 1\] or null, got True"),
    (_run_exp("{look_back_exp}"), "look_back must be true or false, got 1"),
    (_run_exp("{go_again_exp}"), "go_again must be true or false, got 'yes please'"),
    (["run", "{exp}", "--out", "{old_run}"], "already holds 1 missions: pass --resume"),
    (["run", "{exp}", "--out", "{binary_run}", "--resume"], "results.jsonl is a binary file"),
    (["misses", "{tmp}/none", "--row", "ours"], "no sweep at .*none"),
    (["misses", "{old_run}", "--row", "ours"], r"no sweep at .*\(results.jsonl, run.json\)"),
    (["misses", "{folder}"], "required: --row"),
    (["choose-confidence", "{tmp}/none.jsonl"], "no results file"),
    (["choose-confidence", "{binary}"], "is a binary file; expected a run's results.jsonl"),
    (["choose-confidence", "{records}"], "holds no mission records"),
    (["choose-confidence", "{queries_only}"], "holds no mission records"),
    (_run_exp("{bool_bar_exp}"), "min_confidence must be a number in \\[0, 1\\], got True"),
    (_run_exp("{twice_seed_exp}"), "seeds lists 5 more than once"),
    (_run_exp("{twice_model_exp}"), "perception lists ours more than once"),
    (_run_exp("{twice_noise_exp}"), "depth_noise must be true, false or a list of both"),
    (_run_exp("{twice_target_exp}"), "targets lists chair more than once"),
    (_run_exp("{nobars_exp}"), "set_nobars has no min_confidence.json"),
    (["run", "{twice_seed_exp}", "--out", "{ckpt_text}/sub"], "is a file, not a folder"),
    (
        ["regress", "--baseline", "{bad_row_summary}", "--current", "{summary}"],
        "model 'ours' is not a summary row",
    ),
    (["choose-confidence", "{records}", "--out", "{folder}"], "--out .* is a folder"),
    (
        ["regress", "--baseline", "{summary}", "--current", "{not_json}"],
        "--current: .* is not a JSON summary",
    ),
    (
        ["regress", "--baseline", "{plain_json}", "--current", "{summary}"],
        r"--baseline: .* is not a run's summary.json \(no 'models'\)",
    ),
    (["regress", "--baseline", "{tmp}/none.json", "--current", "{summary}"], "--baseline: no summary"),
    (
        ["regress", "--baseline", "{summary}", "--current", "{summary}", "--tolerance", "spl=-1"],
        "must be >= 0",
    ),
    (["regress", "--baseline", "{summary}", "--current", "{summary}", "--tolerance", "spl"], "METRIC=VALUE"),
    (
        ["regress", "--baseline", "{summary}", "--current", "{summary}", "--tolerance", "iou=1"],
        "metric must be",
    ),
    (["regress", "--current", "{summary}"], "required: --baseline"),
    (["bench", "mission", "--load", "-1"], "--load: must be >= 0"),
    (["bench", "mission", "--style", "sepia"], "--style: invalid choice: 'sepia'"),
    (["bench", "mission", "--models", "{folder}"], "--models: .*folder has no ours.pt, refine3d.pt"),
    (["bench", "mission", "--models", "{set_nobars}"], "set_nobars has no min_confidence.json"),
    (["bench", "mission", "--models", "{set_damaged}"], "set_damaged/ours.pt is .*; expected a 2D"),
]


@pytest.mark.parametrize(
    ("argv", "message"), CASES, ids=[f"{i:03d} " + " ".join(c[0][:2]) for i, c in enumerate(CASES)]
)
def test_bad_cli_input_exits_2_with_one_line(argv, message, files, tmp_path, capsys):
    names = {k: str(v) for k, v in files.items()} | {"tmp": str(tmp_path)}
    before = {p: p.read_bytes() if p.is_file() else None for p in tmp_path.rglob("*")}
    assert _run([a.format(**names) for a in argv]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and re.match(r"privnav( [\w-]+)*: error: ", err[0]), err
    assert re.search(message, err[0]), err[0]
    assert "Traceback" not in captured.err and captured.out == ""
    after = {p: p.read_bytes() if p.is_file() else None for p in tmp_path.rglob("*")}
    assert after == before  # nothing written, nothing lost, no folder made


def test_the_table_is_large_and_every_case_distinct():
    assert len(CASES) + len(ENV_CASES) + len(RESET_CASES) + len(STEP_CASES) >= 60
    assert len({" ".join(argv) for argv, _ in CASES}) == len(CASES)


def test_ctrl_c_exits_130_with_one_line_and_keeps_the_run_folder(files, tmp_path, monkeypatch, capsys):
    from envs import runner

    out = tmp_path / "r"

    def interrupted(m):
        raise KeyboardInterrupt

    monkeypatch.setattr(runner, "run_one", interrupted)
    assert _run(["run", str(files["exp"]), "--out", str(out)]) == 130
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.startswith("privnav")]  # besides the progress bar
    assert lines == ["privnav: interrupted: run stopped; finished work is kept"]
    assert "Traceback" not in err and (out / "run.json").is_file()


# ---------------------------------------------------------------- the Python API
ENV_CASES = [
    ("v0", {"scene_seed": "abc"}, ValueError, "scene_seed must be a non-negative integer, got 'abc'"),
    ("v0", {"scene_seed": -1}, ValueError, "scene_seed must be a non-negative integer, got -1"),
    ("continuous", {"scene_seed": 1.5}, ValueError, "scene_seed must be a non-negative integer"),
    ("v0", {"scene_seed": True}, ValueError, "scene_seed must be a non-negative integer, got True"),
    ("v0", {"max_steps": -5}, ValueError, "max_steps must be a positive integer, got -5"),
    ("continuous", {"max_steps": 0}, ValueError, "max_steps must be a positive integer"),
    ("v0", {"max_steps": "10"}, ValueError, "max_steps must be a positive integer, got '10'"),
    ("v0", {"preset": "nope"}, ValueError, "unknown scene preset 'nope'"),
    ("v0", {"preset": "lab", "preset_seed": -1}, ValueError, "preset_seed must be a non-negative integer"),
    ("v0", {"scene_seed": 1, "preset": "lab"}, ValueError, "at most one of scene_seed, scene_seeds, preset"),
    ("v0", {"scene_seeds": "1-3"}, ValueError, "scene_seeds must be a list of non-negative integers"),
    ("v0", {"scene_seeds": [1, -2]}, ValueError, "scene_seeds must be a list of non-negative integers"),
    ("v0", {"scene_seeds": []}, ValueError, "scene_seeds: give at least one seed"),
    ("v0", {"scene_repeat": 0}, ValueError, "scene_repeat must be a positive integer, got 0"),
    ("v0", {"max_geodesic": 40.0}, ValueError, r"max_geodesic must be in \(1.0, 30.0\] m, got 40.0"),
    ("v0", {"max_geodesic": "near"}, ValueError, "max_geodesic must be a distance in metres"),
    ("v0", {"targets": "chair"}, TypeError, "targets must be a sequence of class names"),
    ("v0", {"targets": ()}, ValueError, "targets: give at least one class"),
    ("continuous", {"targets": ("chiar",)}, ValueError, "unknown target class 'chiar'"),
    ("v0", {"continuous": "yes"}, TypeError, "continuous must be True or False, got 'yes'"),
    ("v0", {"depth_noise": 1}, TypeError, "depth_noise must be True or False, got 1"),
    ("continuous", {"normalize_depth": None}, TypeError, "normalize_depth must be True or False"),
    ("v0", {"depth_size": (100, 100)}, ValueError, r"depth_size must be .*multiples of \(16, 12\)"),
    ("v0", {"depth_size": (640,)}, ValueError, "depth_size must be"),
    ("continuous", {"depth_size": "big"}, ValueError, "depth_size must be"),
    ("class", {"render_mode": "human"}, ValueError, "render_mode must be None or 'rgb_array'"),
    ("v0", {"episodes": "{trunc_gz}"}, ValueError, "a truncated gzip file"),
    ("v0", {"episodes": "{list_gz}"}, ValueError, "holds a JSON list"),
    ("v0", {"episodes": "{plain_json}"}, ValueError, "not a gzip JSON episode file"),
]
ENV_IDS = {"v0": "privnav/ObjectNav-v0", "continuous": "privnav/ObjectNavContinuous-v0"}


@pytest.mark.parametrize(("make", "kwargs", "error", "message"), ENV_CASES)
def test_bad_env_arguments_raise(make, kwargs, error, message, files):
    from envs.objectnav import ObjectNavEnv

    kwargs = {k: v.format(**files) if isinstance(v, str) else v for k, v in kwargs.items()}
    with pytest.raises(error, match=message) as raised:
        if make == "class":  # gym.make would wrap an unsupported "human" mode instead
            ObjectNavEnv(**kwargs)
        else:
            gym.make(ENV_IDS[make], **kwargs)
    assert "\n" not in str(raised.value)


@pytest.fixture(scope="module")
def lab_env():
    env = gym.make("privnav/ObjectNav-v0", preset="lab", depth_size=(160, 120))
    env.reset(seed=0)
    yield env
    env.close()


@pytest.fixture(scope="module")
def lab_continuous_env():
    env = gym.make("privnav/ObjectNavContinuous-v0", preset="lab", depth_size=(160, 120))
    env.reset(seed=0)
    yield env
    env.close()


RESET_CASES = [
    ({"seed": -1}, ValueError, "reset seed must be None or a non-negative integer, got -1"),
    ({"seed": "x"}, ValueError, "reset seed must be None or a non-negative integer, got 'x'"),
    ({"seed": 1.5}, ValueError, "reset seed must be"),
    ({"options": [1]}, TypeError, "reset options must be a mapping, got list"),
    ({"options": {"foo": 1}}, ValueError, r"unknown reset options \['foo'\]"),
    ({"options": {"object_category": "chiar"}}, ValueError, "object_category: unknown class 'chiar'"),
    ({"options": {"object_category": "bed"}}, ValueError, "the scene has no 'bed'"),
    ({"options": {"start_position": [-100.0, -100.0]}}, ValueError, "is not on the apartment's floor"),
    ({"options": {"start_position": [math.nan, 1.0]}}, ValueError, "is not on the apartment's floor"),
    ({"options": {"start_position": "here"}}, ValueError, r"start_position must be \[x, y\] in metres"),
    ({"options": {"start_position": [1.0]}}, ValueError, r"start_position must be \[x, y\]"),
    ({"options": {"start_rotation": "north"}}, ValueError, "start_rotation must be a yaw in radians"),
    ({"options": {"start_rotation": math.inf}}, ValueError, "start_rotation must be finite"),
]


@pytest.mark.parametrize(("kwargs", "error", "message"), RESET_CASES)
def test_bad_reset_arguments_raise(kwargs, error, message, lab_env):
    with pytest.raises(error, match=message) as raised:
        lab_env.reset(**kwargs)
    assert "\n" not in str(raised.value)


def test_a_failed_reset_leaves_no_episode_to_step(lab_env):
    """Options refused on their own change nothing: the episode goes on. A reset refused once
    its scene is drawn leaves nothing to step (it stepped the last episode's world with the
    new episode, a reward from a stale distance)."""
    _, info = lab_env.reset(seed=0)
    with pytest.raises(ValueError, match="unknown reset options"):
        lab_env.reset(options={"bogus": 1})
    assert lab_env.step(1)[4]["episode_id"] == info["episode_id"]
    with pytest.raises(ValueError, match="the scene has no 'bed'"):
        lab_env.reset(options={"object_category": "bed"})
    with pytest.raises(RuntimeError, match="call reset"):
        lab_env.step(1)
    obs, info = lab_env.reset(seed=0)
    assert lab_env.observation_space.contains(obs) and lab_env.step(1)[4]["episode_id"] == info["episode_id"]


def test_an_episode_whose_class_no_start_reaches_is_refused_at_reset(files, tmp_path):
    """An episode file's class absent from its scene: refused at reset, not an infinite
    distance and a NaN soft SPL."""
    import gzip

    from envs.episodes import FORMAT
    from envs.objectnav import ObjectNavEnv
    from sim.scenes import scene_for_seed

    absent = next(c for c in ("toilet", "bed", "sofa", "table") if not scene_for_seed(1).objects_of(c))
    ep = {"episode_id": "x", "scene_seed": 1, "start_position": [0.0, 0.0], "start_rotation": 0.0}
    path = tmp_path / "absent.json.gz"
    data = {"format": FORMAT, "episodes": [{**ep, "object_category": absent}]}
    path.write_bytes(gzip.compress(json.dumps(data).encode()))
    env = ObjectNavEnv(episodes=path)
    with pytest.raises(ValueError, match=f"the scene has no {absent!r}"):
        env.reset()
    env.close()


STEP_CASES = [
    ("discrete", 4, "action must be STOP=0, MOVE_FORWARD=1, TURN_LEFT=2 or TURN_RIGHT=3, got 4"),
    ("discrete", -1, "action must be STOP=0, .* got -1"),
    ("discrete", 1.5, "action must be STOP=0, .* got 1.5"),
    ("discrete", "x", "action must be an integer 0..3, got 'x'"),
    ("discrete", None, "action must be an integer 0..3, got None"),
    ("continuous", [0.0, 0.0], r"action must be 3 finite numbers \(linear, angular, stop\)"),
    ("continuous", [math.nan, 0.0, 0.0], "action must be 3 finite numbers"),
    ("continuous", [2.0, 0.0, 0.0], r"action \[2.0, 0.0, 0.0\] outside"),
    ("continuous", "x", "action must be 3 finite numbers"),
]


@pytest.mark.parametrize(("space", "action", "message"), STEP_CASES)
def test_bad_actions_raise_value_error_and_leave_the_episode_as_it_was(
    space, action, message, lab_env, lab_continuous_env
):
    env = lab_env if space == "discrete" else lab_continuous_env
    pose = env.unwrapped._world.pose
    with pytest.raises(ValueError, match=message) as raised:
        env.step(action)
    assert "\n" not in str(raised.value)
    assert env.unwrapped._world.pose == pose
