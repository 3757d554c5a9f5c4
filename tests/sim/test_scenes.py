"""Scene generation: determinism, JSON round trip, validation rules, coverage, exports."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from sim.classes import CLASS_NAMES
from sim.config import from_dict
from sim.scenes import (
    Scene,
    SceneConfig,
    SceneGenerationError,
    SceneValidationError,
    generate,
    generate_from_seed,
    preset,
)

REQUIRED = {
    "chair",
    "sofa",
    "table",
    "desk",
    "bed",
    "cabinet",
    "bookshelf",
    "door",
    "window",
    "picture",
    "curtain",
    "counter",
    "refrigerator",
    "toilet",
    "sink",
    "bathtub",
    "otherfurniture",
    "wall",
    "floor",
}


def test_same_seed_same_json():
    a = generate_from_seed(SceneConfig(num_rooms=4), 11).to_json()
    b = generate_from_seed(SceneConfig(num_rooms=4), 11).to_json()
    c = generate_from_seed(SceneConfig(num_rooms=4), 12).to_json()
    assert a == b
    assert a != c


def test_generate_uses_only_the_callers_generator():
    rng1, rng2 = np.random.default_rng(5), np.random.default_rng(5)
    np.random.seed(0)  # noqa: NPY002 - the legacy global state must not matter
    a = generate(SceneConfig(), rng1).to_json()
    np.random.seed(1)  # noqa: NPY002
    b = generate(SceneConfig(), rng2).to_json()
    assert a == b


def test_json_round_trip_is_byte_identical(apartment_scene):
    text = apartment_scene.to_json()
    again = Scene.from_json(text)
    assert again.to_json() == text
    # and the layout regenerates from config + seed alone
    assert generate_from_seed(again.config, again.seed).to_json() == text
    # the rebuilt scene has the same geometry
    va = np.concatenate([p.vertices for _, p in apartment_scene.parts])
    vb = np.concatenate([p.vertices for _, p in again.parts])
    assert np.array_equal(va, vb)


def test_from_json_rejects_other_formats(apartment_scene):
    from sim.scenes.scene import FORMAT_VERSION

    text = apartment_scene.to_json().replace(f'"format": {FORMAT_VERSION}', '"format": 99')
    with pytest.raises(ValueError, match="format"):
        Scene.from_json(text)


def _random_scenes_validate(count: int) -> None:
    rng = np.random.default_rng(2024)
    for k in range(count):
        config = SceneConfig(num_rooms=int(rng.integers(1, 7)), clutter=int(rng.integers(0, 4)))
        scene = generate_from_seed(config, 1000 + k)
        scene.validate()  # generation validated already; validate again from the layout alone
        assert 1 <= len(scene.rooms) <= 6


def test_40_random_scenes_validate():
    _random_scenes_validate(40)


@pytest.mark.slow  # two minutes on a loaded machine: the 40 above run in make test
def test_200_random_scenes_validate():
    _random_scenes_validate(200)


def test_classes_cover_the_taxonomy():
    seen = set()
    for seed in range(30):
        scene = generate_from_seed(SceneConfig(num_rooms=1 + seed % 6), seed)
        seen |= {o.category for o in scene.objects if o.category}
    assert REQUIRED <= seen, REQUIRED - seen
    assert seen <= set(CLASS_NAMES)


def test_instances_are_unique_and_classed(apartment_scene):
    ids = [o.instance_id for o in apartment_scene.objects]
    assert len(ids) == len(set(ids)) and min(ids) >= 1
    lut = apartment_scene.instance_classes()
    for o in apartment_scene.objects:
        assert lut[o.instance_id] == o.class_id


def test_sizes_and_colours_vary_per_class():
    """Distributions are wide: the same class differs in size and colour across scenes."""
    chairs = [o for s in range(15) for o in generate_from_seed(SceneConfig(), s).objects_of("chair")]
    sizes = np.array([o.size for o in chairs])
    colours = np.array([o.materials["seat"].color for o in chairs])
    assert len(chairs) > 10
    assert (sizes.max(0) - sizes.min(0) > 0.05).all()
    assert colours.std(0).mean() > 0.1


def test_lab_preset_matches_the_paper(lab_scene):
    counts = {c: len(lab_scene.objects_of(c)) for c in ("chair", "sofa", "table", "door")}
    assert counts == {"chair": 2, "sofa": 1, "table": 2, "door": 1}
    assert len(lab_scene.rooms) == 1
    assert lab_scene.objects_of("otherfurniture"), "the lab has some clutter"


def test_every_object_is_reachable(apartment_scene):
    from sim.scenes.navigability import distance_to

    spec, main = apartment_scene.navigable()
    dist = distance_to(main, spec)
    for o in apartment_scene.objects:
        if o.mount != "structure":
            cells = spec.rasterize([o.footprint(spec.resolution)])
            assert dist[cells].min() <= apartment_scene.config.reach_distance


def _with_object(scene, obj):
    return dataclasses.replace(scene, objects=scene.objects + [obj])


def test_validate_rejects_overlap(apartment_scene):
    scene = Scene.from_json(apartment_scene.to_json())
    a = next(o for o in scene.objects if o.mount == "floor")
    b = dataclasses.replace(a, instance_id=9999)
    with pytest.raises(SceneValidationError, match="intersects"):
        _with_object(scene, b).validate()


def test_validate_rejects_floating_furniture(apartment_scene):
    scene = Scene.from_json(apartment_scene.to_json())
    a = next(o for o in scene.objects if o.mount == "floor")
    a.position = (a.position[0], a.position[1], 0.3)
    with pytest.raises(SceneValidationError, match="floor"):
        scene.validate()


def test_validate_rejects_objects_outside(apartment_scene):
    scene = Scene.from_json(apartment_scene.to_json())
    a = next(o for o in scene.objects if o.mount == "floor")
    a.position = (scene.bounds[2] + 2.0, a.position[1], 0.0)
    with pytest.raises(SceneValidationError, match="not inside"):
        scene.validate()


def test_validate_rejects_a_blocked_doorway(apartment_scene):
    scene = Scene.from_json(apartment_scene.to_json())
    d = scene.doorways[0]
    block = dataclasses.replace(
        next(o for o in scene.objects if o.kind == "cabinet" or o.mount == "floor"),
        instance_id=9999,
        position=(d.center[0], d.center[1], 0.0),
        size=(1.4, 1.4, 1.0),
        yaw=0.0,
    )
    # a box standing in the doorway (not inside a room either): either rule may fire
    with pytest.raises(SceneValidationError):
        _with_object(scene, block).validate()


def test_validate_rejects_unreachable_object(apartment_scene):
    # with a reach shorter than the robot's radius no wall-hung object can be approached
    scene = Scene.from_json(apartment_scene.to_json())
    near = dataclasses.replace(scene, config=dataclasses.replace(scene.config, reach_distance=0.1))
    with pytest.raises(SceneValidationError, match="no free cell"):
        near.validate()


def test_validate_rejects_a_sealed_room(apartment_scene):
    scene = Scene.from_json(apartment_scene.to_json())
    sealed = dataclasses.replace(scene, doorways=[])
    with pytest.raises(SceneValidationError, match="not reachable"):
        sealed.validate()


def _doorway_narrowed_to(scene, width):
    """``scene`` with a post in its first doorway that leaves an opening ``width`` wide."""
    d = scene.doorways[0]
    post_len = d.width - width
    offset = -d.width / 2 + width + post_len / 2
    cx, cy = d.center
    post = dataclasses.replace(
        next(o for o in scene.objects if o.mount == "floor"),
        instance_id=9999,
        position=(cx + offset, cy, 0.0) if d.axis == 0 else (cx, cy + offset, 0.0),
        size=(post_len, 0.1, 1.0) if d.axis == 0 else (0.1, post_len, 1.0),
        yaw=0.0,
    )
    return _with_object(scene, post)


def test_passages_between_rooms_are_as_wide_as_a_door_may_be(apartment_scene):
    # 0.43 m lets the 0.36 m base through on the grid's reading (scene 10903 had such a slot
    # beside a chair), but not with the 5 cm a side that a door must leave
    assert apartment_scene.config.robot_radius == 0.18
    with pytest.raises(SceneValidationError, match="narrower than 0.46 m"):
        _doorway_narrowed_to(apartment_scene, 0.43).check_reachability()
    _doorway_narrowed_to(apartment_scene, 0.50).check_reachability()


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("num_rooms", 0),
        ("num_rooms", 7),
        ("layout", "castle"),
        ("wall_thickness", 0.0),
        ("door_width", (0.3, 0.4)),
        ("robot_radius", -1.0),
        ("room_area", (30.0, 10.0)),
        ("max_attempts", 0),
        ("door_height", 5.0),
        ("clutter", -1),
        ("grid_resolution", 1.0),
        ("sensitive", ("toaster",)),
        ("sensitive", "poster"),
    ],
)
def test_invalid_config_names_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        SceneConfig(**{field: value})


def test_unknown_config_key_is_named():
    with pytest.raises(ValueError, match="num_room"):
        from_dict(SceneConfig, {"num_room": 3})


def test_unknown_preset_lists_known():
    with pytest.raises(ValueError, match="lab"):
        preset("nope")


def test_generation_failure_gives_the_reason():
    # rooms of at least 6 m a side cannot come from 36 m^2 of floor split in six
    config = SceneConfig(num_rooms=6, room_area=(36.0, 36.0), min_room_side=6.0, max_attempts=2)
    with pytest.raises(SceneGenerationError, match="cannot split"):
        generate_from_seed(config, 0)


def test_ply_export_carries_labels(tmp_path, lab_scene):
    import trimesh

    from sim.scenes.export import write_ply

    path = tmp_path / "scene.ply"
    write_ply(lab_scene, path)
    mesh = trimesh.load(path, process=False)
    label = np.asarray(mesh.metadata["_ply_raw"]["vertex"]["data"]["label"])
    instance = np.asarray(mesh.metadata["_ply_raw"]["vertex"]["data"]["instance"])
    assert len(label) == len(mesh.vertices) > 10_000
    present = {CLASS_NAMES[c] for c in np.unique(label)}
    assert {"wall", "floor", "chair", "sofa", "table", "door"} <= present
    lut = lab_scene.instance_classes()
    assert np.array_equal(lut[instance], label)
    # only visible surfaces, as in a reconstruction: nothing under the floor, no backs inside walls
    assert mesh.vertices[:, 2].min() > -1e-6
    sofa = lab_scene.objects_of("sofa")[0]
    back = sofa.footprint().exterior.coords[0]  # a corner of the sofa's back, against the wall
    near_back = np.linalg.norm(mesh.vertices[:, :2] - back, axis=1) < 0.02
    assert not np.any(near_back & (instance == sofa.instance_id) & (mesh.vertices[:, 2] < 0.05))


def test_topdown_png(tmp_path, lab_scene):
    from PIL import Image

    from sim.classes import PALETTE
    from sim.scenes.export import topdown_labels, topdown_png

    labels, _ = topdown_labels(lab_scene, 0.05)
    sofa = lab_scene.objects_of("sofa")[0]
    assert (labels == CLASS_NAMES.index("sofa")).sum() * 0.05**2 == pytest.approx(
        sofa.size[0] * sofa.size[1], rel=0.3
    )
    topdown_png(lab_scene, tmp_path / "t.png")
    img = np.asarray(Image.open(tmp_path / "t.png").convert("RGB"))
    assert (img == PALETTE[CLASS_NAMES.index("floor")]).all(-1).any()


def test_sensitive_objects_show_private_text_where_they_belong():
    from sim.sensitive import TEXT_ASPECT, text_texture

    scene = generate_from_seed(preset("privacy"), 0)
    items = [o for o in scene.objects if o.text_face() is not None]
    kinds = sorted(o.materials["face"].kind for o in items)
    assert kinds == sorted(["poster", "poster", "document", "id_card", "passport", "chat"])
    by_id = {o.instance_id: o for o in scene.objects}
    for o in items:
        centre, right, up, (w, h) = o.text_face()
        normal = np.cross(right, up)
        face = o.materials["face"]
        if o.kind == "picture":  # posters hang at the camera's height, facing the room
            assert o.mount == "wall" and abs(normal[2]) < 1e-9
        else:  # on a table or desk top, within its outline
            support = by_id[o.support]
            assert support.kind in ("table", "desk") and support.outline().contains(o.footprint())
            assert o.position[2] == pytest.approx(support.z_range[1])
            assert normal[2] == pytest.approx(1.0) if o.kind == "sheet" else abs(normal[2]) < 1e-9
        assert o.class_id == (CLASS_NAMES.index("picture") if o.kind == "picture" else 255)
        assert w / h == pytest.approx(TEXT_ASPECT[face.kind], rel=0.01)
        img = text_texture(face.kind, face.color, face.seed)
        assert img.shape[1] / img.shape[0] == pytest.approx(TEXT_ASPECT[face.kind], rel=0.01)
        assert (img.min(axis=2) < 40).mean() > 0.005  # there is ink on it


def test_sensitive_lines_come_from_the_seed():
    from sim.sensitive import TEXT_KINDS, sensitive_lines

    for kind in TEXT_KINDS:
        a = sensitive_lines(kind, 3)
        assert a == sensitive_lines(kind, 3) and a != sensitive_lines(kind, 4)
        assert len(a) >= 3 and all(any(c.isdigit() for c in x) or x.replace(" ", "").isalpha() for x in a)
    with pytest.raises(ValueError, match="postcard"):
        sensitive_lines("postcard", 0)


def test_sensitive_objects_go_anywhere_and_failures_are_named():
    config = SceneConfig(num_rooms=3, sensitive=("poster", "document", "monitor", "id_card"))
    scene = generate_from_seed(config, 5)
    assert len([o for o in scene.objects if o.text_face() is not None]) == 4
    scene.validate()
    plain = generate_from_seed(SceneConfig(num_rooms=3), 5)
    assert not [o for o in plain.objects if o.text_face() is not None]
    crowded = SceneConfig(layout="lab", sensitive=("monitor",) * 24, max_attempts=2)
    with pytest.raises(SceneGenerationError, match="monitor"):
        generate_from_seed(crowded, 0)
