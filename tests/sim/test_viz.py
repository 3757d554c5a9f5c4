"""Pictures for people: the depth colour bar reads in metres, maps carry metric axes, labels
keep off the markers, legends name the classes."""

from __future__ import annotations

import numpy as np
from PIL import Image

from sim.viz import class_legend, depth_colorbar, depth_to_rgb, draw_labels, metric_axes, with_depth_colorbar


def test_the_colour_bar_runs_from_0_m_at_the_bottom_to_the_maximum_at_the_top():
    bar = depth_colorbar(300, max_depth=8.0)
    column = bar[:, 8].astype(int)  # inside the bar
    coloured = np.flatnonzero(np.ptp(column, axis=-1) > 20)  # the colours, not the grey title text
    top, bottom = column[coloured[0]], column[coloured[-1]]
    assert np.abs(top - depth_to_rgb(np.array([8.0]))[0]).max() <= 3
    assert np.abs(bottom - depth_to_rgb(np.array([1e-3]))[0]).max() <= 3


def test_with_depth_colorbar_keeps_the_picture_and_adds_the_bar_on_its_right():
    img = np.zeros((200, 300, 3), np.uint8)
    out = with_depth_colorbar(img)
    assert out.shape[0] == 200 and out.shape[1] > 300
    assert (out[:, :300] == img).all()


def test_metric_axes_frame_the_map_without_changing_it():
    img = np.zeros((100, 250, 3), np.uint8)  # 5 m x 2 m at 0.02 m per pixel
    img[:] = (10, 200, 30)
    out = metric_axes(img, origin=(-1.0, 3.0), metres_per_px=0.02)
    # the map sits whole inside the frame
    rows, cols = np.nonzero((out == (10, 200, 30)).all(-1))
    assert rows.max() - rows.min() + 1 == 100 and cols.max() - cols.min() + 1 == 250
    below = out[rows.max() + 2 :, cols.min() : cols.max() + 1]
    assert (below < 128).any()  # tick marks and their numbers under the map
    left = out[rows.min() : rows.max() + 1, : cols.min() - 1]
    assert (left < 128).any()


def test_labels_keep_off_the_markers_and_each_other():
    img = Image.new("RGB", (200, 120), (255, 255, 255))
    markers = [(90, 50, 110, 70), (112, 50, 132, 70), (68, 50, 88, 70)]  # the right and left spots taken
    draw_labels(img, [(100, 60, "chair"), (100, 60, "table")], markers)
    a = np.asarray(img)
    for x0, y0, x1, y1 in markers:
        assert (a[y0:y1, x0:x1] == 255).all(), "a label was written over a marker"
    ink_rows = np.flatnonzero((a < 200).any(axis=(1, 2)))
    assert ink_rows.min() < 50 and ink_rows.max() > 70  # one label above, one below


def test_the_class_legend_shows_each_class_swatch():
    from sim.classes import CLASS_NAMES, PALETTE

    chair, door = CLASS_NAMES.index("chair"), CLASS_NAMES.index("door")
    legend = class_legend([chair, door], width=300, unlabelled="unlabelled")
    for colour in (PALETTE[chair], PALETTE[door], (0, 0, 0)):
        assert (legend == colour).all(-1).sum() > 50
