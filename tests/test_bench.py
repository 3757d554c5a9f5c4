"""``privnav bench env``: its fields, on a few steps (the figures themselves are not asserted:
timings on a shared machine are not tests)."""

import pytest

from envs.bench import MOVE_ACTIONS, bench_env


def test_bench_env_reports_both_action_conventions_against_the_render():
    r = bench_env(steps=6, sizes=((160, 120),))
    size = r["sizes"]["160x120"]
    for key in ("steps_per_s", "steps_per_s_with_stop", "reset_ms", "render_fps", "depth_render_fps"):
        assert size[key] > 0, key
    assert size["ratio"] == pytest.approx(size["steps_per_s"] / size["render_fps"], abs=1e-3)
    assert r["steps_per_s"] == size["steps_per_s"] and r["vector_workers"] == 2
    assert r["vector_steps_per_s"] > 0 and 0 not in MOVE_ACTIONS  # Habitat's random agent never stops


def test_bench_env_refuses_too_few_steps():
    with pytest.raises(ValueError, match="steps"):
        bench_env(steps=1)


def test_machine_reference_times_the_2d_model_and_a_render():
    """bench mission's yardstick: both parts timed, and the whole is their sum."""
    from envs.bench import machine_reference

    r = machine_reference(frames=2)
    assert r["torch_2d_ms"] > 0 and r["render_ms"] > 0
    assert r["ms"] == pytest.approx(r["torch_2d_ms"] + r["render_ms"], abs=0.011)
    with pytest.raises(ValueError, match="frames"):
        machine_reference(frames=0)
