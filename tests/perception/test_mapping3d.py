"""Survey, vertex visibility, label transfer and the 3D vertex metric."""

from __future__ import annotations

import numpy as np
import pytest

from perception.mapping import SurveyFrame, observed_vertices, transfer_to_vertices
from perception.metrics import ConfusionMatrix

K = np.array([[100.0, 0.0, 31.5], [0.0, 100.0, 23.5], [0.0, 0.0, 1.0]])


def test_vertex_metric_by_hand():
    # voxels along x (5 cm): wall (0), wall (0), chair (4); one unlabelled voxel
    centres = np.array([[0.025, 0, 0], [0.075, 0, 0], [0.125, 0, 0], [0.175, 0, 0]])
    labels = np.array([0, 0, 4, 255], np.uint8)
    vertices = np.array(
        [
            [0.01, 0, 0],  # -> wall, gt wall: TP wall
            [0.08, 0, 0],  # -> wall, gt chair: FN chair, FP wall
            [0.13, 0, 0],  # -> chair, gt chair: TP chair
            [0.17, 0, 0],  # nearest labelled centre 0.045 away -> chair, gt wall: FN wall, FP chair
            [1.00, 0, 0],  # no voxel within reach: unlabelled, FN wall
        ]
    )
    gt = np.array([0, 4, 4, 0, 0], np.uint8)
    pred = transfer_to_vertices(centres, labels, vertices, max_distance=0.075)
    assert pred.tolist() == [0, 0, 4, 4, 255]
    cm = ConfusionMatrix()
    cm.update(pred, gt)
    s = cm.summary()
    # wall: TP 1, FP 1, FN 2 -> 1/4; chair: TP 1, FP 1, FN 1 -> 1/3
    assert s["per_class_iou"]["wall"] == pytest.approx(1 / 4)
    assert s["per_class_iou"]["chair"] == pytest.approx(1 / 3)
    assert s["miou"] == pytest.approx((1 / 4 + 1 / 3) / 2)
    assert cm.accuracy()[0] == pytest.approx(1 / 3)  # 1 of 3 wall vertices


def test_observed_vertices_need_their_own_surface_facing_the_camera():
    # a camera at the origin looking along +z at a plane z = 2 (instance 7)
    depth = np.full((48, 64), 2.0, np.float32)
    instance = np.full((48, 64), 7, np.int32)
    frame = SurveyFrame(depth, np.zeros((12, 16, 3), np.uint8), np.eye(4), K, None, instance)
    vertices = np.array([[0, 0, 2.0], [0, 0, 2.0], [0, 0, 2.1], [0, 0, 2.0], [5.0, 0, 2.0]])
    normals = np.array([[0, 0, -1.0], [0, 0, -1.0], [0, 0, -1.0], [0, 0, 1.0], [0, 0, -1.0]])
    instances = np.array([7, 3, 7, 7, 7])
    seen = observed_vertices(vertices, normals, instances, [frame])
    # seen; another instance at that pixel; 10 cm behind the surface; facing away; off-image
    assert seen.tolist() == [True, False, False, False, False]


def test_oracle_2d_input_maps_a_scene_above_95_miou():
    from perception.evaluate3d import evaluate_rows

    rows = [("lifted", "oracle", "lifted"), ("fused", "oracle", "fused")]
    result = evaluate_rows(rows, [2000], progress=False)
    # what remains is 5 cm voxels mixing classes at their borders (pictures, doors on walls)
    assert result["lifted"]["miou"] > 0.95
    assert result["fused"]["miou"] > 0.95


def test_stage_confusion_follows_a_class_through_2d_lifting_and_refinement():
    """The oracle's 2D stage gives a class all its own pixels and its lifted map nearly all
    its vertices; ``ours`` is followed through the refinement too, over the same pixels and
    vertices."""
    from perception.evaluate3d import stage_confusion

    oracle = stage_confusion("chair", [0], "oracle", progress=False)["stages"]
    assert set(oracle) == {"2d", "lifted"}
    assert oracle["2d"]["shares"] == {"chair": 1.0} and oracle["lifted"]["shares"]["chair"] > 0.95
    ours = stage_confusion("chair", [0], progress=False)["stages"]
    assert set(ours) == {"2d", "lifted", "refined"}
    assert ours["2d"]["total"] == oracle["2d"]["total"]
    assert ours["lifted"]["total"] == ours["refined"]["total"] == oracle["lifted"]["total"] > 0
    for stage in ours.values():
        assert 0.0 < sum(stage["shares"].values()) <= 1.0 + 1e-6
        assert list(stage["shares"].values()) == sorted(stage["shares"].values(), reverse=True)


def test_the_mappings_that_never_read_fusion_give_the_same_labels_without_its_pass():
    """``build_map(fuse=False)`` (stage-confusion, missions) skips the fusion pass only for the
    mappings ``reads_fusion`` says never read it: their labels and probabilities are the same."""
    from perception.evaluate3d import (
        MAPPINGS,
        load_refiners,
        predictor_for,
        reads_fusion,
        survey_scene,
        voxel_predictions,
    )
    from perception.mapping import build_map

    frames = survey_scene(0).frames[::3]
    predictor = predictor_for("ours")
    fused, lifted_only = build_map(frames, predictor), build_map(frames, predictor, fuse=False)
    unread = [m for m in MAPPINGS if not reads_fusion(m)]
    assert set(unread) >= {"lifted", "refine3d"}
    refiners = load_refiners(unread)
    for mapping in unread:
        a, b = (voxel_predictions(m, mapping, refiners.get(mapping)) for m in (fused, lifted_only))
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]), mapping
    # and the pass does matter to the mappings that read it
    assert not np.array_equal(
        voxel_predictions(fused, "fused")[1], voxel_predictions(lifted_only, "fused")[1]
    )


def test_refinement_rows_need_ours_and_known_mappings():
    from perception.evaluate3d import evaluate_rows

    with pytest.raises(ValueError, match="trained on 'ours'"):
        evaluate_rows([("x", "depth_only", "refine3d")], [2000], progress=False)
    with pytest.raises(ValueError, match="mapping must be one of"):
        evaluate_rows([("x", "ours", "voxels")], [2000], progress=False)


def test_a_survey_in_another_style_has_the_same_layout_and_other_colours():
    from perception.evaluate3d import survey_scene

    classic, home = survey_scene(2001, "classic"), survey_scene(2001)  # home: the default
    assert np.array_equal(classic.vertices, home.vertices) and np.array_equal(classic.labels, home.labels)
    assert len(classic.frames) == len(home.frames)
    pairs = zip(classic.frames, home.frames, strict=True)
    assert any(not np.array_equal(a.rgb_ulr, b.rgb_ulr) for a, b in pairs)


def test_a_checkpoint_folder_missing_files_is_named_before_any_work(tmp_path):
    from perception.evaluate3d import evaluate_rows

    with pytest.raises(ValueError, match=r"has no ours\.pt, refine3d\.pt"):
        evaluate_rows([("ours", "ours", "refine3d"), ("o", "oracle", "lifted")], [2000], models_dir=tmp_path)
