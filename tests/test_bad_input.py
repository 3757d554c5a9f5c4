"""Bad input: exit 2 with one line naming the problem, before any work, and no traceback
(or ``ValueError`` from the Python API). Each case can fail: its message is matched."""

from __future__ import annotations

import json

import gymnasium as gym
import pytest

from envs.cli import main


@pytest.fixture
def files(tmp_path):
    f = {
        "afile": tmp_path / "afile",
        "bad_yaml": tmp_path / "bad.yaml",
        "list_yaml": tmp_path / "list.yaml",
        "not_json": tmp_path / "summary.txt",
        "exp": tmp_path / "exp.yaml",
        "typo_exp": tmp_path / "typo.yaml",
        "summary": tmp_path / "summary.json",
    }
    f["afile"].write_text("I am a file\n")
    f["bad_yaml"].write_text("num_rooms: [2,\n")
    f["list_yaml"].write_text("- num_rooms: 2\n")
    f["not_json"].write_text("not json\n")
    f["exp"].write_text("name: t\nscenes: {presets: [lab]}\nperception: [oracle]\n")
    f["typo_exp"].write_text("name: t\nscenes: {presets: [lab]}\nperception: [oracle, ourz]\n")
    f["summary"].write_text(json.dumps({"name": "s", "missions": 0, "models": {}}))
    return f


CASES = [
    (["scene", "gen", "--seed", "1", "--config", "{bad_yaml}", "--out", "{tmp}/s"], "not valid YAML"),
    (["scene", "gen", "--seed", "1", "--config", "{list_yaml}", "--out", "{tmp}/s"], "must hold a mapping"),
    (["scene", "gen", "--seed", "1", "--out", "{afile}"], "is an existing file"),
    (["run", "{bad_yaml}", "--out", "{tmp}/r"], "not valid YAML"),
    (["run", "{exp}", "--out", "{afile}"], "is an existing file"),
    (["run", "{exp}", "--out", "{tmp}/r", "--workers", "0"], "--workers: must be >= 1"),
    (["run", "{exp}", "--out", "{tmp}/r", "--workers", "-3"], "--workers: must be >= 1"),
    (["run", "{typo_exp}", "--out", "{tmp}/r"], "unknown model 'ourz'"),
    (["demo", "--out", "{afile}"], "is an existing file"),
    (["navigate", "--preset", "lab", "--out", "{afile}"], "is an existing file"),
    (["navigate", "--preset", "lab", "--perception", "ourz"], "unknown model 'ourz'"),
    (["bench", "planner", "--pairs", "0"], "--pairs: must be >= 1"),
    (["bench", "mission", "--load", "-1"], "--load: must be >= 0"),
    (
        ["regress", "--baseline", "{summary}", "--current", "{not_json}"],
        "--current: .* is not a JSON summary",
    ),
    (
        ["regress", "--baseline", "{summary}", "--current", "{summary}", "--tolerance", "spl=-1"],
        "must be >= 0",
    ),
    (["regress", "--baseline", "{tmp}/none.json", "--current", "{summary}"], "--baseline: no summary"),
    (["choose-confidence", "{tmp}/none.jsonl"], "no results file"),
]


@pytest.mark.parametrize(
    ("argv", "message"), CASES, ids=[" ".join(c[0][:2]) + f" {i}" for i, c in enumerate(CASES)]
)
def test_bad_cli_input_exits_2_with_one_line(argv, message, files, tmp_path, capsys):
    import re

    names = {k: str(v) for k, v in files.items()} | {"tmp": str(tmp_path)}
    before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    try:
        rc = main([a.format(**names) for a in argv])
    except SystemExit as e:  # argparse refuses a flag's value before main's handler runs
        rc = e.code
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and re.match(r"privnav( [\w-]+)*: error: ", err[0]), err
    assert re.search(message, err[0]), err[0]
    after = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    assert after == before  # nothing written, nothing lost


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"scene_seed": "abc"}, "scene_seed must be a non-negative integer"),
        ({"scene_seed": -1}, "scene_seed must be a non-negative integer"),
        ({"max_steps": -5}, "max_steps must be a positive integer"),
        ({"max_steps": 0}, "max_steps must be a positive integer"),
    ],
)
def test_bad_env_arguments_raise_value_error(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gym.make("privnav/ObjectNav-v0", **kwargs)


def test_a_start_off_the_floor_is_refused():
    env = gym.make("privnav/ObjectNav-v0", preset="lab", depth_size=(160, 120))
    for start in ([-100.0, -100.0], [float("nan"), 1.0], "here"):
        with pytest.raises(ValueError, match="start_position"):
            env.reset(seed=0, options={"start_position": start})
    env.close()
