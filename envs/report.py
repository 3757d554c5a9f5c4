"""A mission's run folder: metrics.json, the semantic map PLY, pictures and report.html.

The pictures use only what the robot built (its semantic map and nav map) and
its public frames (depth, 16x12 RGB enlarged); the ground-truth goal regions are
drawn for scoring, as outlines.
"""

from __future__ import annotations

import base64
import html
import io
import json
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from sim.classes import CLASS_NAMES, IGNORE, PALETTE, colorize
from sim.scenes.export import atomic_write_bytes
from sim.viz import (
    contact_sheet,
    depth_to_rgb,
    draw_labels,
    enlarge,
    font,
    metric_axes,
    stack,
    with_depth_colorbar,
    write_png,
)

SCALE = 4  # pixels per nav-map cell in the pictures


def semantic_topdown(result, max_height: float = 2.0) -> np.ndarray:
    """(rows, cols) class of the highest labelled voxel below ``max_height`` (the ceiling is
    not part of the picture) per nav-map cell (255: none)."""
    return result.semantic_map.topdown_on(result.navmap.spec, result.voxel_labels, max_height)


def _crop(result) -> tuple[int, int, int, int]:
    """Rows and columns of the nav map the robot knows something about, with a margin."""
    known = np.argwhere(result.navmap.grid != 2)
    (r0, c0), (r1, c1) = known.min(0) - 4, known.max(0) + 5
    h, w = result.navmap.grid.shape
    return max(r0, 0), min(r1, h), max(c0, 0), min(c1, w)


ROUTE, PATHS = (40, 90, 255), (255, 140, 0)
VALID, INVALID = (0, 170, 0), (220, 0, 0)


def _goal_region_overlay(img: np.ndarray, result, scene, goals, px, cell_px: float) -> None:
    """Paint each queried class's goal regions (view points) on ``img``: a 2-px outline in the
    class's colour edged in black, so that it stands out on any floor, over a sparse hatch
    that leaves the map under it readable."""
    from scipy import ndimage

    centres = goals.spec.cell_centres()
    rows, cols = np.indices(img.shape[:2])
    hatch = (rows + cols) % 6 == 0
    half = cell_px / 2
    for cls in result.metrics["targets"]:
        mask = np.zeros(img.shape[:2], bool)
        for o in scene.objects_of(cls):
            for x, y in centres[goals.region(o.instance_id)]:
                gx, gy = px(x, y)
                r0, c0 = max(int(gy - half), 0), max(int(gx - half), 0)
                mask[r0 : int(gy + half) + 1, c0 : int(gx + half) + 1] = True
        colour = np.array(PALETTE[CLASS_NAMES.index(cls)])
        img[mask & hatch] = colour
        img[ndimage.binary_dilation(mask) & ~mask] = (30, 30, 30)
        img[mask & ~ndimage.binary_erosion(mask, iterations=2)] = colour


def mission_picture(result, scene=None) -> np.ndarray:
    """Top-down picture in metres: the semantic map over the nav map (unknown grey, occupied
    dark), the ground-truth goal regions (view points) of the queried classes (outlined and
    hatched in the class's colour), the mapping route (blue) with its start and the mission's
    end, candidate paths (orange), goals (rings), stops (green valid, red otherwise) labelled
    by class off the markers, and a key to the marks below."""
    spec = result.navmap.spec
    r0, r1, c0, c1 = _crop(result)
    grid = result.navmap.grid
    base = np.full((*grid.shape, 3), 255, np.uint8)
    base[grid == 2] = (200, 200, 200)
    base[grid == 1] = (90, 90, 90)
    sem = semantic_topdown(result)
    base[sem != IGNORE] = colorize(sem[sem != IGNORE])
    pixels = np.repeat(np.repeat(base[r0:r1, c0:c1][::-1], SCALE, 0), SCALE, 1)
    height = (r1 - r0) * SCALE

    def px(x: float, y: float) -> tuple[float, float]:
        return (
            ((x - spec.origin[0]) / spec.resolution - c0) * SCALE,
            height - ((y - spec.origin[1]) / spec.resolution - r0) * SCALE,
        )

    if scene is not None:
        from envs.scoring import SceneGoals

        goals = result.goals if result.goals is not None else SceneGoals(scene)  # scoring's, cached
        cell_px = SCALE * goals.spec.resolution / spec.resolution
        _goal_region_overlay(pixels, result, scene, goals, px, cell_px)
    img = Image.fromarray(np.ascontiguousarray(pixels))
    draw = ImageDraw.Draw(img)
    route = [px(x, y) for x, y, _ in result.mapping_trajectory]
    if len(route) > 1:
        draw.line(route, fill=ROUTE, width=2)
    for r in result.candidates:  # each drive on its own: a second one starts elsewhere
        for path in (r.path,) if r.first_drive is None else (r.first_drive.path, r.path):
            if len(path) > 1:
                draw.line([px(x, y) for x, y, _ in path], fill=PATHS, width=2)
    markers, labels = [], []
    for r in result.candidates:
        if r.goal is not None:
            gx, gy = px(*r.goal[:2])
            draw.ellipse([gx - 6, gy - 6, gx + 6, gy + 6], outline=(0, 0, 0), width=2)
            markers.append((gx - 7, gy - 7, gx + 7, gy + 7))
        if r.stop is not None:
            sx, sy = px(*r.stop[:2])
            draw.ellipse(
                [sx - 4, sy - 4, sx + 4, sy + 4], fill=VALID if r.valid else INVALID, outline=(0, 0, 0)
            )
            markers.append((sx - 5, sy - 5, sx + 5, sy + 5))
            labels.append((sx, sy, r.cls))
    if route:  # the start, filled; the end, hollow: it frames the last stop rather than hiding it
        x, y = route[0]
        draw.rectangle([x - 6, y - 6, x + 6, y + 6], fill=(255, 255, 255), outline=(0, 0, 0), width=2)
        markers.append((x - 7, y - 7, x + 7, y + 7))
        labels.append((x, y, "start"))
    for x, y in _mission_end(result, px):
        draw.rectangle([x - 9, y - 9, x + 9, y + 9], outline=(0, 0, 0), width=3)
        markers.append((x - 10, y - 10, x + 10, y + 10))
        labels.append((x, y, "end"))
    draw_labels(img, labels, markers)
    origin = (spec.origin[0] + c0 * spec.resolution, spec.origin[1] + r0 * spec.resolution)
    framed = metric_axes(np.asarray(img), origin, spec.resolution / SCALE)
    return stack([framed, _marker_key(framed.shape[1])])


def _mission_end(result, px) -> list[tuple[float, float]]:
    """Where the robot ended the mission (after its second drives, ``envs.mission.go_again``,
    which come after every other), else the end of its mapping route."""
    if result.end is not None:
        return [px(*result.end[:2])]
    if len(result.mapping_trajectory):
        return [px(*result.mapping_trajectory[-1][:2])]
    return []


def _marker_key(width: int) -> np.ndarray:
    """One row per kind of mark in :func:`mission_picture`, drawn as it is drawn there."""
    f = font(12)
    entries = [
        ("line", ROUTE, "mapping route"),
        ("line", PATHS, "path to a candidate"),
        ("ring", None, "goal"),
        ("dot", VALID, "stop: valid"),
        ("dot", INVALID, "stop: not valid"),
        ("square", (255, 255, 255), "start"),
        ("end", None, "end (where the robot stopped last)"),
        ("region", (188, 189, 34), "goal region (view points), in the class's colour"),
    ]
    img = Image.new("RGB", (width, 20 * ((len(entries) + 1) // 2) + 8), (255, 255, 255))
    draw = ImageDraw.Draw(img)
    for k, (kind, colour, text) in enumerate(entries):
        x, y = 8 + (k % 2) * (width // 2), 6 + 20 * (k // 2)
        cx, cy = x + 10, y + 7
        if kind == "line":
            draw.line([(x, cy), (x + 20, cy)], fill=colour, width=2)
        elif kind == "ring":
            draw.ellipse([cx - 6, cy - 6, cx + 6, cy + 6], outline=(0, 0, 0), width=2)
        elif kind == "dot":
            draw.ellipse([cx - 4, cy - 4, cx + 4, cy + 4], fill=colour, outline=(0, 0, 0))
        elif kind == "square":
            draw.rectangle([cx - 6, cy - 6, cx + 6, cy + 6], fill=colour, outline=(0, 0, 0), width=2)
        elif kind == "end":
            draw.rectangle([cx - 8, cy - 8, cx + 8, cy + 8], outline=(0, 0, 0), width=3)
        else:
            for d in range(0, 20, 6):
                draw.line([(x + d, y + 13), (x + d + 6, y + 1)], fill=colour)
            draw.rectangle([x - 1, y - 1, x + 21, y + 15], outline=(30, 30, 30))
            draw.rectangle([x, y, x + 20, y + 14], outline=colour, width=2)
        draw.text((x + 28, y), text, fill=(0, 0, 0), font=f)
    return np.asarray(img)


def navmap_picture(result) -> np.ndarray:
    """The robot's nav map (free white, occupied black, unknown grey) on the crop of
    :func:`mission_picture`, in metres."""
    spec = result.navmap.spec
    r0, r1, c0, c1 = _crop(result)
    cells = result.navmap.image()[::-1][r0:r1, c0:c1][::-1]
    origin = (spec.origin[0] + c0 * spec.resolution, spec.origin[1] + r0 * spec.resolution)
    return metric_axes(np.repeat(np.repeat(cells, SCALE, 0), SCALE, 1), origin, spec.resolution / SCALE)


def frame_thumbnails(result, n: int = 8) -> np.ndarray:
    """Depth and enlarged 16x12 RGB of ``n`` frames spread over the mission."""
    frames = result.frames
    pick = np.linspace(0, len(frames) - 1, min(n, len(frames))).astype(int)
    tiles = [
        np.concatenate([depth_to_rgb(frames[i].depth[::4, ::4]), enlarge(frames[i].rgb_ulr, 10)], axis=1)
        for i in pick
    ]
    sheet = contact_sheet(tiles, cols=2, labels=[f"frame {i}: depth | 16x12 RGB" for i in pick])
    return with_depth_colorbar(sheet)


def _png_b64(rgb: np.ndarray) -> str:
    buf = io.BytesIO()
    Image.fromarray(rgb).save(buf, format="PNG")
    return base64.b64encode(buf.getvalue()).decode()


CLASS_HEAD = [
    "class",
    "gt",
    "generated",
    "valid",
    "covered",
    "duplicate",
    "wrong object",
    "stop valid",
    "chance",
]


def class_table(metrics: dict) -> list[list[str]]:
    """Rows of the Table IV-style summary: class, gt, generated, valid (identity-checked),
    covered, duplicates, wrong objects, valid by the stop rule, and a random stop's chance."""
    rows = []
    for cls, s in metrics["per_class"].items():
        rows.append(
            [
                cls,
                str(s["gt"]),
                str(s["generated"]),
                f"{s['valid']}/{s['generated']}",
                str(s["covered"]),
                str(s["duplicates"]),
                str(s["wrong_object"]),
                f"{s['stop_valid']}/{s['generated']}",
                _pct(s["chance_stop_precision"]),
            ]
        )
    return rows


def format_table(metrics: dict) -> str:
    """The per-class table and totals as plain text (what ``privnav demo`` prints)."""
    head = CLASS_HEAD
    rows = class_table(metrics)
    widths = [max(len(head[i]), *(len(r[i]) for r in rows)) for i in range(len(head))]
    line = "  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True))
    out = [line, "-" * len(line)]
    out += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    out.append(
        f"precision {_pct(metrics['grounding_precision'])}  "
        f"stop precision {_pct(metrics['stop_precision'])}  "
        f"chance {_pct(metrics['chance_stop_precision'])}  "
        f"recall {_pct(metrics['grounding_recall'])}  "
        f"success {_pct(metrics['success'])}  SPL {_num(metrics['spl'])}"
    )
    if metrics.get("absent_classes"):
        out.append(f"absent from the scene (not scored): {', '.join(metrics['absent_classes'])}")
    return "\n".join(out)


def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:.1f}%"


def _privileged(m: dict) -> str:
    """A warning beside an exploration that read the answer key."""
    return (
        " (PRIVILEGED: stand points from the ground-truth rooms)" if m.get("exploration") == "survey" else ""
    )


def _dropped_line(dropped: list[dict]) -> str:
    """How many clusters of the queried classes gave no candidate, by reason."""
    if not dropped:
        return "No cluster was dropped."
    by = {}
    for d in dropped:
        by[d["reason"]] = by.get(d["reason"], 0) + 1
    reasons = ", ".join(f"{n} {html.escape(r)}" for r, n in sorted(by.items()))
    return f"{len(dropped)} clusters gave no candidate ({reasons}; listed in metrics.json as dropped)."


def _num(x) -> str:
    return "-" if x is None else f"{x:.3f}"


def write_run(result, out: Path, scene=None) -> Path:
    """Write the run folder; returns the path of report.html."""
    from perception.reconstruction import write_semantic_ply

    out = Path(out)
    m = result.metrics
    atomic_write_bytes(out / "metrics.json", json.dumps(m, indent=1).encode())
    write_semantic_ply(result.semantic_map.points(), result.voxel_labels, out / "semantic_map.ply")
    picture = mission_picture(result, scene)
    write_png(out / "map.png", picture)
    navmap = navmap_picture(result)
    write_png(out / "navmap.png", navmap)
    thumbs = frame_thumbnails(result)
    write_png(out / "frames.png", thumbs)
    rows = "".join(
        "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in class_table(m)
    )
    cand_rows = "".join(
        "<tr>"
        + "".join(
            f"<td>{html.escape(str(v))}</td>"
            for v in (
                c["class"],
                c["goal"],
                c["stop"],
                c["status"],
                c["verdict"],
                c["instance"],
                c["cluster_instance"],
                c["size"],
                c["confidence"],
            )
        )
        + "</tr>"
        for c in m["candidates"]
    )
    head = "".join(f"<th>{html.escape(h)}</th>" for h in CLASS_HEAD)
    query_rows = "".join(
        "<tr>"
        + "".join(
            f"<td>{html.escape(str(v))}</td>"
            for v in (q["class"], _pct(q["success"]), _num(q["spl"]), q["shortest"], q["driven"], q["start"])
        )
        + "</tr>"
        for q in m["per_query"]
    )
    absent = (
        f"<p>Absent from the scene, not scored: {html.escape(', '.join(m['absent_classes']))}.</p>"
        if m["absent_classes"]
        else ""
    )
    legend = "".join(
        f'<span class="sw" style="background:rgb{tuple(int(v) for v in PALETTE[k])}"></span>{html.escape(n)} '
        for k, n in enumerate(CLASS_NAMES)
    )

    page = f"""<!doctype html>
<html><head><meta charset="utf-8"><title>privnav mission: {html.escape(m["perception"])}</title>
<style>
body {{ font-family: sans-serif; margin: 24px; color: #222; }}
table {{ border-collapse: collapse; margin: 8px 0 16px; }}
td, th {{ border: 1px solid #bbb; padding: 3px 8px; text-align: right; }}
td:first-child, th:first-child {{ text-align: left; }}
.kpi {{ display: inline-block; margin-right: 24px; font-size: 20px; }}
.sw {{ display: inline-block; width: 12px; height: 12px; margin: 0 3px 0 8px; border: 1px solid #666; }}
img {{ image-rendering: pixelated; border: 1px solid #ccc; }}
</style></head><body>
<h1>Object-goal mission: perception <code>{html.escape(m["perception"])}</code>, mapping
<code>{html.escape(m["mapping"])}</code></h1>
<p><span class="kpi">precision <b>{_pct(m["grounding_precision"])}</b></span>
<span class="kpi">stop precision <b>{_pct(m["stop_precision"])}</b></span>
<span class="kpi">chance <b>{_pct(m["chance_stop_precision"])}</b></span>
<span class="kpi">recall <b>{_pct(m["grounding_recall"])}</b></span>
<span class="kpi">success <b>{_pct(m["success"])}</b></span>
<span class="kpi">SPL <b>{"-" if m["spl"] is None else f"{m['spl']:.3f}"}</b></span>
<span class="kpi">collisions <b>{m["collisions"]}</b></span></p>
<p>{m["frames"]} frames (640x480 depth + 16x12 RGB; 2D inference on
<code>{html.escape(str(m.get("backend", "torch")))}</code>), {m["voxels"]} voxels, median plan
{"-" if m["plan_ms_median"] is None else f"{m['plan_ms_median']:.1f} ms"}, path {m["path_length"]:.1f} m,
{m["seconds"]} s.</p>
<p>Exploration <code>{html.escape(str(m.get("exploration")))}</code>{_privileged(m)}: {m.get("viewpoints")}
viewpoints, {m.get("explore_path_m")} m driven, ended by
<code>{html.escape(str(m.get("explore_ended")))}</code>;
coverage of the reachable floor {_pct(m.get("coverage"))}
({_pct(m.get("semantic_coverage"))} looked over in segmented frames; both scored, never used);
{m.get("retraces", 0)} drives back along its own way (retraces),
{m.get("gap_crossings", 0)} crossings of a gap only the known margin opens,
{m.get("look_backs", 0)} look-backs at floor only driven through,
{m.get("second_looks", 0)} second looks at unsure clusters before grounding,
{m.get("went_again", 0)} second drives to goals a failed drive left far behind.
{_dropped_line(m.get("dropped", []))}</p>
<h2>Per class (valid / generated, as in the paper's Table IV)</h2>
<p>valid: the candidate's cluster is made of an instance of the class, its stop is one of that
instance's view points, and no earlier candidate claimed the instance. stop valid: the paper's
literal rule (a stop at any view point of the class). chance: the share of the explored free space
that is a view point of the class, what a random stop would score by the stop rule.</p>
<table><tr>{head}</tr>{rows}</table>
<h2>Per query (Habitat's success and SPL: every queried class present is one episode)</h2>
<table><tr><th>class</th><th>success</th><th>SPL</th><th>shortest (m)</th><th>driven (m)</th>
<th>start</th></tr>{query_rows}</table>{absent}
<h2>Semantic map, nav map, route and candidates</h2>
<p>Robot's semantic map (top-down, in metres) over its nav map (grey unknown, dark occupied), with
the key to its marks below it. The ground-truth goal regions of the queried classes (view points:
free cells within 1.0 m that see the instance) are outlined and hatched in the class's colour;
the robot never reads them, the scoring does.</p>
<img src="data:image/png;base64,{_png_b64(picture)}" alt="semantic top-down map">
<p>{legend}</p>
<h2>Navigation map</h2>
<img src="data:image/png;base64,{_png_b64(navmap)}" alt="navigation map">
<h2>Candidates</h2>
<table><tr><th>class</th><th>goal</th><th>stop</th><th>status</th><th>verdict</th><th>instance (stop)</th>
<th>instance (cluster)</th><th>voxels</th><th>confidence</th></tr>{cand_rows}</table>
<h2>Privacy</h2>
<p>The robot sensed only 640x480 depth and 16x12 RGB; no picture on this page holds RGB finer than
16x12. What an attacker could read back from each input form is measured by
<code>privnav privacy-audit</code> (docs/privacy/privacy.md).</p>
<h2>What the robot sensed</h2>
<img src="data:image/png;base64,{_png_b64(thumbs)}" alt="depth and 16x12 RGB frames">
</body></html>
"""
    path = out / "report.html"
    atomic_write_bytes(path, page.encode())
    return path
