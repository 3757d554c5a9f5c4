"""Appearance styles: the same layout re-dressed, class colours shared, a held-out style."""

import json

import numpy as np
import pytest

from sim.scenes import SceneConfig, scene_for_seed
from sim.scenes.scene import Scene
from sim.scenes.styles import KEPT_ROLES, SHIFTED_SHAPES, restyle


@pytest.mark.parametrize("style", ["home", "shifted"])
def test_a_style_keeps_the_layout_and_redresses_the_rest(style):
    classic, styled = scene_for_seed(7, "classic"), scene_for_seed(7, style)
    assert styled.config.style == style and classic.config.style == "classic"
    assert scene_for_seed(7).config.style == "home"  # the default dress
    assert [r.kind for r in styled.rooms] == [r.kind for r in classic.rooms]
    changed = 0
    for a, b in zip(classic.objects, styled.objects, strict=True):
        assert (a.kind, a.category, a.instance_id, a.position, a.yaw, a.size) == (
            b.kind,
            b.category,
            b.instance_id,
            b.position,
            b.yaw,
            b.size,
        )
        for role in a.materials:
            if role in KEPT_ROLES or a.materials[role].kind == "glass":
                assert b.materials[role] == a.materials[role]  # print faces, fittings, glass
            else:
                changed += b.materials[role] != a.materials[role]
        # parts that wore one material still do (a cabinet's body and its doors)
        for r1 in a.materials:
            for r2 in a.materials:
                if a.materials[r1] == a.materials[r2]:
                    assert b.materials[r1] == b.materials[r2]
    assert changed > 20
    assert styled.lighting != classic.lighting
    again = Scene.from_json(styled.to_json())  # a styled scene round-trips
    assert json.loads(again.to_json()) == json.loads(styled.to_json())
    assert scene_for_seed(7, style).to_json() == styled.to_json()  # and repeats


def test_classic_is_the_catalogs_own_dress():
    scene = scene_for_seed(3)
    assert restyle(scene, "classic", np.random.default_rng(0)) is scene
    with pytest.raises(ValueError, match="style"):
        restyle(scene, "gothic", np.random.default_rng(0))
    with pytest.raises(ValueError, match="style"):
        SceneConfig(style="gothic")


def test_the_shifted_style_draws_shape_details_training_never_sees():
    seen = {}
    for seed in range(8):
        for o in scene_for_seed(seed, "shifted").objects:
            for name, rule in SHIFTED_SHAPES.get(o.kind, {}).items():
                if name in o.params:
                    seen.setdefault((o.kind, name), []).append(o.params[name])
                    if isinstance(rule, tuple) and isinstance(rule[0], float) and o.params[name] != 0.0:
                        assert rule[0] <= o.params[name] <= rule[1]
    legs = seen[("chair", "leg")]
    assert min(legs) >= 0.05  # the catalog's chairs have legs of 0.03-0.05 m
    assert np.mean(seen[("chair", "arms")]) > 0.6  # the catalog gives 30% of chairs arms


def test_home_colours_are_shared_across_classes():
    """Under ``classic`` every table top is wood; dressed as a home, tables and desks draw from
    one palette, so their colours overlap."""

    def top_colours(style, kind):
        return [
            o.materials["top"].color
            for seed in range(24)
            for o in scene_for_seed(seed, style).objects
            if o.kind == kind
        ]

    def hue_spread(colours):
        import colorsys

        return np.std([colorsys.rgb_to_hsv(*c)[0] for c in colours])

    assert hue_spread(top_colours("home", "table")) > 2 * hue_spread(top_colours("classic", "table"))


def test_a_preset_that_names_its_dress_is_not_redressed_silently(tmp_path):
    """The privacy preset keeps its attackers' dress: a mission, the env or ``navigate`` that
    asks for another style is refused before any work; a preset that names none takes any."""
    import gymnasium as gym

    from envs import runner
    from sim.scenes import dressed_preset, preset

    assert preset("privacy").style == "classic" and dressed_preset("privacy", "classic").style == "classic"
    assert dressed_preset("lab", "shifted").style == "shifted" and preset("lab").style == "home"
    with pytest.raises(ValueError, match="preset privacy is dressed 'classic'.*ask for style classic"):
        dressed_preset("privacy", "home")
    exp = tmp_path / "exp.yaml"
    exp.write_text("scenes: {presets: [privacy]}\nperception: [oracle]\n")
    with pytest.raises(ValueError, match="scenes: preset privacy is dressed 'classic'"):
        runner.load_experiment(exp)
    with pytest.raises(ValueError, match="preset privacy is dressed 'classic'"):
        gym.make("privnav/ObjectNav-v0", preset="privacy")
    assert runner.mission_scene("preset:privacy", "classic").config.style == "classic"
