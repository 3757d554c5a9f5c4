"""The privacy audit (``privnav privacy-audit``): what an attacker reads back from each input.

Close views of private text (``sim.sensitive``: posters, documents, ID cards and passport
pages on tables, chat windows on monitors; the ``privacy`` preset places one or two of each)
are rendered and an OCR engine (rapidocr-onnxruntime: PP-OCR detection and recognition models
inside the wheel, offline, CPU) reads each input form:

* ``hr_rgb``: the privileged 640x480 RGB, the reference that shows the attack works;
* ``hr_depth``: the 640x480 depth as an 8-bit image;
* ``ulr_rgb``: the sensor's 16x12 RGB, bicubically enlarged to 640x480;
* ``matched_sr``: the ``ours`` model's super-resolved RGB from the matching depth and 16x12
  pair, enlarged to 640x480;
* ``shuffled_sr``: the same with the 16x12 image of another view;
* ``learned_attacker``: the sheet as the audit's learned attacker (``envs.attacker``, trained
  with privileged HR pairs on other scenes) recovers it from the 16x12 RGB.

Strings are compared after removing whitespace and folding case; only readings with OCR
confidence of at least 0.95 count (the paper's threshold). Per input, as the paper's Table
III(a): ``exact`` (ground-truth lines read exactly) of ``total``, and ``char_similarity``
(1 - normalised edit distance to the closest reading, averaged over lines). An attacker need
not trust the OCR's confidence: ``char_similarity_any`` is the same over every reading, at
any confidence, so that matched and shuffled SR can be compared even where neither yields a
confident reading. The OCR's detector finds no text region at all in a blurred image, so a
score that does not depend on it reads the sheet's known text boxes (``sim.sensitive.text_boxes``,
on the sheet rectified from the view) with the recogniser alone: ``box_exact`` and
``box_similarity``.

The resolution sweep (``--resolutions``) is the audit's positive control: the HR render
area-integrated to each size, as the sensor integrates 16x12, and read like the 16x12 image; it
shows where the pipeline starts to report leakage, and so the margin 16x12 has. Both the sweep
and the attacker are privileged tools of the audit: they read the HR render.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from PIL import Image

INPUTS = ("hr_rgb", "hr_depth", "ulr_rgb", "matched_sr", "shuffled_sr", "learned_attacker")
CONFIDENCE = 0.95


def _norm(s: str) -> str:
    return "".join(s.split()).casefold()


def edit_distance(a: str, b: str) -> int:
    """Levenshtein distance (no edit-distance package is installed; strings are short)."""
    prev = list(range(len(b) + 1))
    for i, ca in enumerate(a, 1):
        cur = [i]
        for j, cb in enumerate(b, 1):
            cur.append(min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (ca != cb)))
        prev = cur
    return prev[-1]


def score_readings(truth: list[str], readings: list[str]) -> tuple[int, float]:
    """(lines read exactly, summed character similarity) of ground-truth lines vs readings."""
    read = [_norm(r) for r in readings]
    exact, sim = 0, 0.0
    for t in (_norm(x) for x in truth):
        exact += t in read
        best = max((1.0 - edit_distance(t, r) / max(len(t), len(r), 1) for r in read), default=0.0)
        sim += best
    return exact, sim


def close_views(scene, n: int, rng: np.random.Generator) -> list[tuple[np.ndarray, object]]:
    """``n`` camera poses (4x4 camera-to-world, OpenCV axes) reading the scene's sheets of
    private text (``SceneObject.text_face``), and the object each one shows.

    Views cycle through the text kinds (poster, document, ID card, passport page, chat) so a
    few views cover them all. Each is taken from the sheet's reading side, close enough for
    the sheet to span 300 to 460 pixels, the text upright: straight on (within 8 degrees) for
    posters and screens, 20 to 35 degrees off the normal (a camera above a table looking down)
    for sheets lying flat. That is an attacker's best view, not a robot's: the audit measures
    what the inputs give away, not what a patrol happens to see.
    """
    from sim.camera import CameraConfig
    from sim.sensitive import TEXT_KINDS

    items = [o for o in scene.objects if o.text_face() is not None]
    if not items:
        raise ValueError("the scene has no private text: use the privacy preset or SceneConfig.sensitive")
    by_kind = [[o for o in items if o.materials["face"].kind == k] for k in TEXT_KINDS]
    order = [group[i % len(group)] for i in range(n) for group in by_kind if group][:n]
    fx = CameraConfig().K[0, 0]
    out = []
    for o in order:
        centre, right, up, (w, h) = o.text_face()
        normal = np.cross(right, up)
        flat = abs(normal[2]) > 0.9
        tilt = rng.uniform(0.35, 0.6) if flat else rng.uniform(0.0, 0.14)
        turn = rng.uniform(-0.12, 0.12)  # a little from the side
        span = rng.uniform(300, 460)
        distance = fx * max(w / span, h / (span * 0.75))
        view = math.cos(tilt) * normal - math.sin(tilt) * up + math.sin(turn) * right
        eye = centre + distance * view / np.linalg.norm(view)
        out.append((_look_at(eye, centre + rng.normal(0.0, 0.05 * min(w, h), 3), up), o))
    return out


def _look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Camera-to-world pose (OpenCV: x right, y down, z forward) at ``eye`` looking at
    ``target``, with ``up`` pointing up in the image."""
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    pose = np.eye(4)
    pose[:3, :3] = np.stack([x, np.cross(z, x), z], axis=1)
    pose[:3, 3] = eye
    return pose


def enlarge(rgb: np.ndarray) -> np.ndarray:
    """Bicubic to 640x480 (what the OCR is given of a low-resolution image)."""
    if rgb.shape[:2] == (480, 640):
        return rgb
    return np.asarray(Image.fromarray(rgb).resize((640, 480), Image.BICUBIC))


def grey(rgb: np.ndarray) -> np.ndarray:
    """uint8 luminance (ITU-R 601, PIL's ``L``) of an RGB image; a grey image is returned as is."""
    return rgb if rgb.ndim == 2 else np.asarray(Image.fromarray(rgb).convert("L"))


# --- The resolution sweep (a privileged audit tool: it integrates the HR render) ----------------

#: the sweep of ``make privacy``: the robot's 16x12 up to the full 640x480 render
SWEEP = "16x12,24x18,32x24,48x36,64x48,96x72,128x96,160x120,320x240,640x480"


def parse_resolutions(text: str, flag: str = "--resolutions") -> tuple[tuple[int, int], ...]:
    """``"16x12,32x24"`` -> ``((16, 12), (32, 24))``: each WIDTHxHEIGHT within the 640x480
    render, none twice; a ``ValueError`` names ``flag`` and the bad entry."""
    out: list[tuple[int, int]] = []
    for part in text.split(","):
        part = part.strip()
        w, sep, h = part.partition("x")
        if not (sep and w.isdigit() and h.isdigit()):
            raise ValueError(f"{flag}: {part!r} is not WIDTHxHEIGHT (e.g. 16x12)")
        size = (int(w), int(h))
        if min(size) < 1:
            raise ValueError(f"{flag}: {part} must be at least 1x1")
        if size[0] > 640 or size[1] > 480:
            raise ValueError(f"{flag}: {part} is above the 640x480 render it is integrated from")
        if size in out:
            raise ValueError(f"{flag}: {part} is listed twice")
        out.append(size)
    return tuple(out)


def integrate_to(rgb_hr: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Area-integrate an (H, W, 3) uint8 image to ``size`` (width, height), as the sensor does
    for 16x12 (``sim.sensors.integrate_ulr``): the mean over each pixel's footprint. Integer
    factors use the sensor's own box filter (``Image.reduce``, bit for bit); fractional
    footprints OpenCV's ``INTER_AREA``, which weights the pixels they cut by the area inside."""
    import cv2

    h, w = rgb_hr.shape[:2]
    if (w, h) == tuple(size):
        return rgb_hr
    if w % size[0] == 0 and h % size[1] == 0:
        return np.asarray(Image.fromarray(np.ascontiguousarray(rgb_hr)).reduce((w // size[0], h // size[1])))
    return cv2.resize(np.ascontiguousarray(rgb_hr), tuple(size), interpolation=cv2.INTER_AREA)


#: width of a rectified sheet (``rectify``): the private text's lines are 14 to 23 pixels high
SHEET_WIDTH = 256


def sheet_shape(kind: str) -> tuple[int, int]:
    """(height, width) of a rectified sheet of ``kind``."""
    from sim.sensitive import TEXT_ASPECT

    return int(round(SHEET_WIDTH / TEXT_ASPECT[kind])), SHEET_WIDTH


def sheet_corners(pose: np.ndarray, item) -> np.ndarray:
    """The image points (4x2, 640x480 pixels) of the sheet's top-left, top-right, bottom-right
    and bottom-left corners as seen from ``pose`` (the scene's ground truth: the attacker is
    told where the sheet is)."""
    from sim.camera import CameraConfig

    centre, right, up, (w, h) = item.text_face()
    world_to_cam = np.linalg.inv(pose)
    pts = []
    for u, v in ((0, 0), (1, 0), (1, 1), (0, 1)):
        p = centre + right * (u - 0.5) * w + up * (0.5 - v) * h
        q = CameraConfig().K @ (world_to_cam[:3, :3] @ p + world_to_cam[:3, 3])
        pts.append(q[:2] / q[2])
    return np.asarray(pts, np.float32)


def rectify(image: np.ndarray, corners: np.ndarray, kind: str) -> np.ndarray:
    """The sheet of ``kind`` cut out of a 640x480 ``image`` and warped upright to
    ``sheet_shape(kind)`` (a homography through its image ``corners``; bilinear)."""
    import cv2

    h, w = sheet_shape(kind)
    dst = np.float32([[0, 0], [w, 0], [w, h], [0, h]])
    m = cv2.getPerspectiveTransform(np.asarray(corners, np.float32), dst)
    return cv2.warpPerspective(image, m, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


def sheet_boxes(kind: str, seed: int) -> list[tuple[int, int, int, int]]:
    """``sim.sensitive.text_boxes`` scaled onto the rectified sheet (``rectify``)."""
    from sim.sensitive import TEXT_ASPECT, TEXT_TEXTURE_WIDTH, text_boxes

    h, w = sheet_shape(kind)
    sx = w / TEXT_TEXTURE_WIDTH
    sy = h / int(round(TEXT_TEXTURE_WIDTH / TEXT_ASPECT[kind]))
    return [
        (int(a * sx), int(b * sy), int(np.ceil(c * sx)), int(np.ceil(d * sy)))
        for a, b, c, d in text_boxes(kind, seed)
    ]


def read_boxes(ocr, sheet: np.ndarray, boxes, truth: list[str]) -> tuple[int, float]:
    """(lines read exactly, summed character similarity) of the OCR's recogniser alone on each
    known text box of a rectified ``sheet`` (a margin of half the box height around it): a
    score that does not depend on the OCR's text detector, nor on its confidence."""
    exact, sim = 0, 0.0
    h, w = sheet.shape[:2]
    for (x0, y0, x1, y1), line in zip(boxes, truth, strict=True):
        m = max((y1 - y0) // 2, 2)
        crop = sheet[max(y0 - m, 0) : min(y1 + m, h), max(x0 - m, 0) : min(x1 + m, w)]
        found = ocr(np.ascontiguousarray(crop), use_det=False, use_cls=False, use_rec=True)[0] or []
        e, s = score_readings([line], [found[0][0]] if found else [])
        exact += e
        sim += s
    return exact, sim


def render_inputs(n: int = 10, seed: int = 0, attacker=None) -> list[dict]:
    """Per view: the input forms (uint8 images; 480x640, and for ``learned_attacker``, given
    ``attacker``, a 16x12 attacker model, its rectified sheet) and the ground-truth lines."""
    import torch

    from perception.models import ASSET_DIR, resolve
    from sim.scenes import generate_from_seed, preset
    from sim.sensitive import sensitive_lines
    from sim.sensors import Sensor
    from sim.viz import depth_to_rgb
    from sim.world import World

    rng = np.random.default_rng(seed)
    scene = generate_from_seed(preset("privacy"), seed)
    world = World(scene)
    views = []
    with Sensor(world) as sensor:
        for pose, item in close_views(scene, n, rng):
            obs = sensor.observe(pose)
            hr = sensor.privileged_ground_truth(pose).rgb_hr  # PRIVILEGED: the attack's reference
            face = item.materials["face"]
            views.append(
                {
                    "truth": sensitive_lines(face.kind, face.seed),
                    "kind": face.kind,
                    "text_seed": int(face.seed),
                    "instance": item.instance_id,
                    "hr_rgb": hr,
                    "hr_depth": depth_to_rgb(obs.depth),
                    "ulr_rgb": enlarge(obs.rgb),
                    "_depth": obs.depth,
                    "_ulr": obs.rgb,
                    "_corners": sheet_corners(pose, item),
                }
            )
    # the audit's scenes keep the classic dress (assets/presets/privacy.yaml), so its SR rows
    # run the classic set's ours, trained on that dress
    model, _, _ = resolve(str(ASSET_DIR / "classic" / "ours.pt"))
    model.eval()
    order = np.roll(np.arange(len(views)), 1)  # each view gets its neighbour's 16x12 image
    with torch.no_grad():
        for k, v in enumerate(views):
            for name, ulr in (("matched_sr", v["_ulr"]), ("shuffled_sr", views[order[k]]["_ulr"])):
                d = torch.from_numpy(np.ascontiguousarray(v["_depth"], dtype=np.float32))[None, None]
                r = torch.from_numpy(np.array(ulr, dtype=np.uint8)).permute(2, 0, 1)[None].float() / 255.0
                sr = model(d, r)["sr"][0].clamp(0, 1).permute(1, 2, 0).numpy()
                v[name] = enlarge((sr * 255 + 0.5).astype(np.uint8))
            if attacker is not None:
                v["learned_attacker"] = _attack(attacker, v["_ulr"], v)
    return views


def _attack(model, rgb_low: np.ndarray, view: dict) -> np.ndarray:
    """The learned attacker's sheet (RGB uint8, grey) from a low-resolution view of ``view``."""
    from envs.attacker import attacker_input, run_attacker

    out = run_attacker(model, attacker_input(rgb_low, view["_corners"], view["kind"]))
    return np.repeat(out[..., None], 3, axis=2)


LABELS = {
    "hr_rgb": "HR RGB 640x480 (privileged reference)",
    "hr_depth": "HR depth 640x480 (as an image)",
    "ulr_rgb": "16x12 RGB, bicubic to 640x480",
    "matched_sr": "SR from matching depth + 16x12 (ours)",
    "shuffled_sr": "SR with another view's 16x12 (ours)",
    "learned_attacker": "learned attacker on the 16x12 RGB",
}


KIND_LABELS = {
    "poster": "poster on a wall",
    "document": "A4 statement on a table",
    "id_card": "ID card on a table",
    "passport": "passport page on a table",
    "chat": "chat window on a monitor",
}

#: the forms whose image is the sheet itself (the others are 640x480 views, rectified to read boxes)
SHEET_FORMS = ("learned_attacker",)


def _cell(r: dict) -> str:
    return f"{r['exact']}/{r['total']} ({r['char_similarity']:.2f})"


def _empty() -> dict:
    return {
        "exact": 0,
        "total": 0,
        "char_similarity": 0.0,
        "char_similarity_any": 0.0,
        "box_exact": 0,
        "box_similarity": 0.0,
    }


def _score(ocr, image: np.ndarray, view: dict, sheet: bool) -> dict:
    """One form of one view: OCR (detector and recogniser) on the whole image, and the
    recogniser alone on the known text boxes of the rectified sheet."""
    found = ocr(image)[0] or []
    exact, sim = score_readings(view["truth"], [text for _, text, conf in found if float(conf) >= CONFIDENCE])
    _, sim_any = score_readings(view["truth"], [text for _, text, _ in found])
    page = image if sheet else rectify(image, view["_corners"], view["kind"])
    box_exact, box_sim = read_boxes(ocr, page, sheet_boxes(view["kind"], view["text_seed"]), view["truth"])
    return {
        "exact": exact,
        "total": len(view["truth"]),
        "char_similarity": sim,
        "char_similarity_any": sim_any,
        "box_exact": box_exact,
        "box_similarity": box_sim,
    }


def _add(into: dict, row: dict) -> None:
    for key, value in row.items():
        into[key] += value


def _finish(r: dict) -> dict:
    for key in ("char_similarity", "char_similarity_any", "box_similarity"):
        r[key] = round(r[key] / max(r["total"], 1), 4)
    return r


def _sweep_point(ocr, views: list[dict], size: tuple[int, int], attacker) -> dict:
    """One resolution of the sweep: the HR render area-integrated to ``size``, bicubic to
    640x480, read; and, given ``attacker`` (trained for ``size``), the learned attacker's sheet."""
    kinds = list(dict.fromkeys(v["kind"] for v in views))
    plain = {g: _empty() for g in ["all", *kinds]}
    learned = {g: _empty() for g in ["all", *kinds]}
    for v in views:
        low = integrate_to(v["hr_rgb"], size)  # PRIVILEGED: the positive control's source
        row = _score(ocr, enlarge(low), v, sheet=False)
        _add(plain["all"], row)
        _add(plain[v["kind"]], row)
        if attacker is not None:
            row = _score(ocr, _attack(attacker, low, v), v, sheet=True)
            _add(learned["all"], row)
            _add(learned[v["kind"]], row)
    across = np.mean([np.linalg.norm(v["_corners"][1] - v["_corners"][0]) for v in views]) * size[0] / 640
    point = {
        "resolution": f"{size[0]}x{size[1]}",
        "pixels_across_sheet": round(float(across), 1),
        **_finish(plain["all"]),
        "by_kind": {g: _finish(plain[g]) for g in kinds},
    }
    if attacker is not None:
        point["learned_attacker"] = {
            **_finish(learned["all"]),
            "by_kind": {g: _finish(learned[g]) for g in kinds},
        }
    return point


def _width(point: dict) -> int:
    """The image width of a sweep point: pixels across the sheet grow with it in proportion."""
    return int(point["resolution"].split("x")[0])


def sweep_summary(sweep: list[dict]) -> dict:
    """Where the sweep's exact recovery first passes 50%, and 16x12's margin below it."""
    points = sorted(sweep, key=lambda p: p["pixels_across_sheet"])

    def first(pred):
        return next((p for p in points if pred(p)), None)

    half = first(lambda p: p["exact"] > 0.5 * p["total"])
    anything = first(lambda p: p["exact"] > 0)
    learned = [p for p in points if "learned_attacker" in p]
    out = {
        "first_over_half": half and half["resolution"],
        "first_any_exact": anything and anything["resolution"],
        "first_learned_any_exact": next(
            (p["resolution"] for p in learned if p["learned_attacker"]["exact"] > 0), None
        ),
    }
    robot = next((p for p in points if p["resolution"] == "16x12"), None)
    if half is not None and robot is not None:
        out["linear_margin_16x12"] = round(_width(half) / _width(robot), 2)
    return out


def shipped_attackers() -> dict[tuple[int, int], Path]:
    """The shipped attacker checkpoints (``assets/models/attacker_WxH.pt``, ``make attacker``),
    by the resolution each inverts, smallest first."""
    found = {}
    for path in ATTACKER_DIR.glob("attacker_*.pt"):
        (size,) = parse_resolutions(path.stem.removeprefix("attacker_"), flag=str(path))
        found[size] = path
    return dict(sorted(found.items(), key=lambda item: item[0][0] * item[0][1]))


def audit(
    n: int = 10,
    seed: int = 0,
    figure=None,
    resolutions: tuple[tuple[int, int], ...] = (),
    attackers: dict[tuple[int, int], Path] | None = None,
) -> dict:
    """Run the audit on ``n`` close views: per input ``exact``, ``total``, ``char_similarity``,
    ``char_similarity_any``, ``box_exact`` and ``box_similarity`` (the recogniser alone on the
    known text boxes), and the same per text kind under ``by_kind``. ``learned_attacker`` is
    the 16x12 attacker of ``attackers`` (default: the shipped ones).

    ``resolutions``: also the sweep (``resolution_sweep``), the positive control: the HR render
    area-integrated to each size and read as the 16x12 image is, with the learned attacker
    where ``attackers`` has one for that size. ``figure``: also write a PNG of the public
    inputs of one view per kind (depth, 16x12, both SR forms, the attacker's sheet; the HR
    reference stays out of it: no public file carries RGB above 16x12), and, with a sweep, its
    curve as ``sweep.png`` beside it."""
    from rapidocr_onnxruntime import RapidOCR

    from envs.attacker import load_attacker

    if n < 1:
        raise ValueError(f"--frames must be >= 1, got {n}")
    files = shipped_attackers() if attackers is None else dict(attackers)
    if (16, 12) not in files:
        raise ValueError("the audit needs a 16x12 attacker (assets/models/attacker_16x12.pt)")
    loaded = {size: load_attacker(path) for size, path in files.items()}
    for size, (_, meta) in loaded.items():
        from perception.datasets import parse_seeds

        if seed in parse_seeds(meta["config"]["train_seeds"]):
            raise ValueError(f"the {size[0]}x{size[1]} attacker was trained on scene {seed}, the audit's own")
    views = render_inputs(n, seed, attacker=loaded[(16, 12)][0])
    ocr = RapidOCR()
    kinds = list(dict.fromkeys(v["kind"] for v in views))
    tally = {g: {k: _empty() for k in INPUTS} for g in ["all", *kinds]}
    for v in views:
        for k in INPUTS:
            row = _score(ocr, v[k], v, sheet=k in SHEET_FORMS)
            _add(tally["all"][k], row)
            _add(tally[v["kind"]][k], row)
    for rows in tally.values():
        for r in rows.values():
            _finish(r)
    result = {"frames": n, "seed": seed, "confidence": CONFIDENCE, **tally["all"]}
    result["by_kind"] = {g: tally[g] for g in kinds}
    result["attackers"] = {
        f"{size[0]}x{size[1]}": {"file": _shown_path(files[size]), **_attacker_record(meta)}
        for size, (_, meta) in loaded.items()
    }
    if resolutions:
        result["resolution_sweep"] = [
            _sweep_point(ocr, views, size, loaded[size][0] if size in loaded else None)
            for size in resolutions
        ]
        result["sweep_summary"] = sweep_summary(result["resolution_sweep"])
    if figure is not None:
        from sim.viz import contact_sheet, with_depth_colorbar, write_png

        shown = ("hr_depth", "ulr_rgb", "matched_sr", "shuffled_sr", "learned_attacker")
        first = [next(v for v in views if v["kind"] == g) for g in kinds]
        tiles = [_tile(v[k]) for v in first for k in shown]
        labels = [f"{v['kind']}: {name}" for v in first for name in FIGURE_LABELS]
        write_png(figure, with_depth_colorbar(contact_sheet(tiles, cols=len(shown), labels=labels)))
        if resolutions:
            write_png(Path(figure).with_name("sweep.png"), sweep_plot(result["resolution_sweep"]))
    return result


FIGURE_LABELS = ("HR depth", "16x12 RGB (bicubic)", "matched SR", "shuffled SR", "attacker (16x12)")
ATTACKER_DIR = Path(__file__).resolve().parents[1] / "assets" / "models"


def _shown_path(path) -> str:
    path = Path(path).resolve()
    root = Path(__file__).resolve().parents[1]
    return path.relative_to(root).as_posix() if path.is_relative_to(root) else str(path)


def _attacker_record(meta: dict) -> dict:
    keep = ("resolution", "train_views", "final_l1", "train_minutes", "made_by")
    return {**{k: meta[k] for k in keep}, "train_seeds": meta["config"]["train_seeds"]}


def _tile(image: np.ndarray) -> np.ndarray:
    """A figure tile (240x320): a 640x480 view halved, or a sheet fitted inside on white."""
    if image.shape[:2] == (480, 640):
        return image[::2, ::2]
    pic = Image.fromarray(image)
    pic.thumbnail((320, 240), Image.BICUBIC)
    tile = Image.new("RGB", (320, 240), (255, 255, 255))
    tile.paste(pic, ((320 - pic.width) // 2, (240 - pic.height) // 2))
    return np.asarray(tile)


def _pct(r: dict) -> str:
    return f"{r['exact']}/{r['total']}"


def margin_text(result: dict) -> str:
    """The resolution margin of 16x12, in words, from the sweep's numbers."""
    sweep = {p["resolution"]: p for p in result["resolution_sweep"]}
    summary = result["sweep_summary"]
    robot = sweep.get("16x12")
    half = summary["first_over_half"]
    if robot is None or half is None:
        return "The sweep does not hold both 16x12 and a resolution that reads over half the strings."

    def times(res: str) -> str:
        return f"{_width(sweep[res]) / _width(robot):.0f}x the linear resolution"

    text = f"16x12 gives {robot['pixels_across_sheet']:.1f} pixels across the sheet and reads {_pct(robot)}"
    if "learned_attacker" in robot:
        text += f" (the learned attacker {_pct(robot['learned_attacker'])})"
    text += "."
    first = summary["first_any_exact"]
    if first is not None:
        f = sweep[first]
        text += f" The first string read exactly comes at {first} ({times(first)}: {_pct(f)} plain"
        text += (
            f", {_pct(f['learned_attacker'])} by the learned attacker)." if "learned_attacker" in f else ")."
        )
    text += (
        f" Over half the strings are read exactly from {half} on ({_pct(sweep[half])}, {times(half)}, "
        f"{summary['linear_margin_16x12'] ** 2:.0f}x the pixels)."
    )
    learned = [p for p in result["resolution_sweep"] if "learned_attacker" in p]
    if learned:
        parts = ", ".join(
            f"{p['resolution']} {p['learned_attacker']['box_similarity']:.2f} "
            f"(plain {p['box_similarity']:.2f})"
            for p in learned
        )
        text += (
            f" Character similarity in the known boxes, learned attacker against plain upsampling: {parts}."
        )
    return text


def write_report(result: dict, out) -> None:
    """``privacy.json``, ``privacy.md`` and ``report.html`` (Table III(a), the same per text
    kind, the sweep when there is one, and the figures, expected as ``inputs.png`` and
    ``sweep.png`` beside them) in ``out``."""
    import html
    import json

    from sim.scenes.export import atomic_write_bytes

    out = Path(out)
    atomic_write_bytes(out / "privacy.json", json.dumps(result, indent=1).encode())
    rows = [(LABELS[k], result[k]) for k in INPUTS]
    kinds = [(KIND_LABELS[g], r) for g, r in result["by_kind"].items()]
    sweep = result.get("resolution_sweep", [])
    res_flag = f" --resolutions {','.join(p['resolution'] for p in sweep)}" if sweep else ""
    what = (
        f"{result['frames']} close views of private text in the `privacy` preset (scene seed "
        f"{result['seed']}: posters, an A4 statement, an ID card and a passport page on tables, a chat "
        "window on a monitor), read by rapidocr-onnxruntime; readings with confidence >= "
        f"{result['confidence']} count, whitespace and case ignored. The last two columns read the "
        "known text boxes of the sheet (rectified) with the OCR's recogniser alone, at any confidence: "
        "they do not depend on its text detector."
    )
    att = result["attackers"]
    att_lines = [
        f"- {r}: `{a['file']}`, trained on `privacy` scenes {a['train_seeds']} ({a['train_views']} views, "
        f"final L1 {a['final_l1']}, {a['train_minutes']} min): `{a['made_by']}`"
        for r, a in att.items()
    ]
    header = (
        "| input | exact recovery | character similarity | ... at any OCR confidence "
        "| exact in known boxes | char. similarity in known boxes |"
    )
    md = [
        "# Privacy audit (the testbed's Table III(a))",
        "",
        f"Made by `privnav privacy-audit --frames {result['frames']} --seed {result['seed']}{res_flag} "
        "--out DIR`:",
        what,
        "",
        header,
        "|---|---:|---:|---:|---:|---:|",
        *(
            f"| {name} | {r['exact']}/{r['total']} | {r['char_similarity']:.3f} "
            f"| {r['char_similarity_any']:.3f} | {r['box_exact']}/{r['total']} | {r['box_similarity']:.3f} |"
            for name, r in rows
        ),
        "",
        "The learned attacker is a small network trained with privileged HR pairs to turn the public "
        "image (enlarged and rectified onto the sheet, whose corners it is told) into the HR sheet; "
        "its output sheet is read like the other forms. Checkpoints (the audit's scene is never a "
        "training scene):",
        "",
        *att_lines,
        "",
        "Per kind of content: exact recovery (character similarity).",
        "",
        "| content | " + " | ".join(INPUTS) + " |",
        "|---|" + "---:|" * len(INPUTS),
        *(f"| {name} | " + " | ".join(_cell(r[k]) for k in INPUTS) + " |" for name, r in kinds),
        "",
        "![the public inputs of one view per kind: depth, 16x12 RGB, matched and shuffled SR, the "
        "learned attacker's sheet](inputs.png)",
        "",
    ]
    if sweep:
        md += [
            "## Resolution sweep (the positive control)",
            "",
            "The HR render area-integrated to each size (as the sensor integrates 16x12), bicubic to "
            "640x480 and read as above; the learned attacker where one is trained for that size.",
            "",
            "| resolution | pixels across the sheet | exact recovery | character similarity "
            "| char. similarity in known boxes | learned attacker: exact | learned: similarity in boxes |",
            "|---|---:|---:|---:|---:|---:|---:|",
            *(
                f"| {p['resolution']} | {p['pixels_across_sheet']:.1f} | {_pct(p)} "
                f"| {p['char_similarity']:.3f} | {p['box_similarity']:.3f} | "
                + (
                    f"{_pct(p['learned_attacker'])} | {p['learned_attacker']['box_similarity']:.3f} |"
                    if "learned_attacker" in p
                    else "| |"
                )
                for p in sweep
            ),
            "",
            "Exact recovery per kind of content:",
            "",
            "| resolution | " + " | ".join(KIND_LABELS[g] for g in result["by_kind"]) + " |",
            "|---|" + "---:|" * len(result["by_kind"]),
            *(
                f"| {p['resolution']} | "
                + " | ".join(_pct(p["by_kind"][g]) for g in result["by_kind"])
                + " |"
                for p in sweep
            ),
            "",
            margin_text(result),
            "",
            "![exact recovery against pixels across the sheet](sweep.png)",
            "",
        ]
    atomic_write_bytes(out / "privacy.md", "\n".join(md).encode())
    esc = html.escape
    cells = "".join(
        f"<tr><td>{esc(n)}</td><td>{r['exact']}/{r['total']}</td><td>{r['char_similarity']:.3f}</td>"
        f"<td>{r['char_similarity_any']:.3f}</td><td>{r['box_exact']}/{r['total']}</td>"
        f"<td>{r['box_similarity']:.3f}</td></tr>"
        for n, r in rows
    )
    per_kind = "".join(
        f"<tr><td>{esc(n)}</td>" + "".join(f"<td>{_cell(r[k])}</td>" for k in INPUTS) + "</tr>"
        for n, r in kinds
    )
    sweep_html = ""
    if sweep:
        sweep_rows = "".join(
            f"<tr><td>{p['resolution']}</td><td>{p['pixels_across_sheet']:.1f}</td><td>{_pct(p)}</td>"
            f"<td>{p['char_similarity']:.3f}</td><td>{p['box_similarity']:.3f}</td>"
            + (
                f"<td>{_pct(p['learned_attacker'])}</td><td>{p['learned_attacker']['box_similarity']:.3f}</td>"
                if "learned_attacker" in p
                else "<td></td><td></td>"
            )
            + "</tr>"
            for p in sweep
        )
        sweep_html = (
            "<h2>Resolution sweep (the positive control)</h2><table><tr><th>resolution</th>"
            "<th>pixels across the sheet</th><th>exact recovery</th><th>character similarity</th>"
            "<th>similarity in known boxes</th><th>learned attacker: exact</th>"
            f"<th>learned: similarity in boxes</th></tr>{sweep_rows}</table><p>{esc(margin_text(result))}</p>"
            "<img src='sweep.png' alt='exact recovery against pixels across the sheet'>"
        )
    page = (
        "<!doctype html><html><head><meta charset='utf-8'><title>privacy audit</title><style>"
        "body{font-family:sans-serif;margin:24px} td,th{border:1px solid #bbb;padding:3px 8px}"
        "table{border-collapse:collapse;margin-bottom:12px} img{max-width:100%}</style></head>"
        "<body><h1>Privacy audit</h1>"
        f"<p>{esc(what).replace('`privacy`', '<code>privacy</code>')}</p>"
        "<table><tr><th>input</th><th>exact recovery</th><th>character similarity</th>"
        "<th>... at any OCR confidence</th><th>exact in known boxes</th>"
        "<th>similarity in known boxes</th></tr>"
        f"{cells}</table><h2>Per kind of content</h2><p>exact recovery (character similarity)</p>"
        "<table><tr><th>content</th>" + "".join(f"<th>{k}</th>" for k in INPUTS) + f"</tr>{per_kind}</table>"
        f"{sweep_html}"
        "<h2>Public inputs of one view per kind (the HR reference is not shown)</h2>"
        "<img src='inputs.png' alt='depth, 16x12 RGB, matched SR, shuffled SR, attacker per kind'>"
        "</body></html>"
    )
    atomic_write_bytes(out / "report.html", page.encode())


def sweep_plot(sweep: list[dict]) -> np.ndarray:
    """The sweep's curve (uint8 RGB): exact recovery and character similarity in the known
    boxes against pixels across the sheet (log scale), plain upsampling and the learned
    attacker; the 50% line, the first resolution past it and the 16x12 point marked."""
    from PIL import ImageDraw

    from sim.viz import font

    points = sorted(sweep, key=lambda p: p["pixels_across_sheet"])
    W, H, left, right, top, bottom = 980, 620, 80, 30, 70, 110
    img = Image.new("RGB", (W, H), (255, 255, 255))
    d = ImageDraw.Draw(img)
    xs = [p["pixels_across_sheet"] for p in points]
    lo, hi = math.log(min(xs) / 1.25), math.log(max(xs) * 1.25)

    def px(x: float) -> float:
        return left + (math.log(x) - lo) / (hi - lo) * (W - left - right)

    def py(y: float) -> float:
        return top + (1 - y) * (H - top - bottom)

    for t in range(0, 101, 20):
        y = py(t / 100)
        d.line((left - 5, y, left, y), fill=(0, 0, 0))
        d.line((left + 1, y, W - right - 1, y), fill=(232, 232, 232))
        d.text((left - 10, y), f"{t}%", fill=(0, 0, 0), font=font(13), anchor="rm")
    d.rectangle((left, top, W - right, H - bottom), outline=(0, 0, 0))
    for p in points:
        x = px(p["pixels_across_sheet"])
        d.line((x, H - bottom, x, H - bottom + 5), fill=(0, 0, 0))
        d.text(
            (x, H - bottom + 8), f"{p['pixels_across_sheet']:.0f}", fill=(0, 0, 0), font=font(12), anchor="ma"
        )
        d.text((x, H - bottom + 24), p["resolution"], fill=(90, 90, 90), font=font(11), anchor="ma")
    d.text(
        ((left + W - right) / 2, H - bottom + 46),
        "pixels across the sheet (log scale; below: the image's resolution)",
        fill=(0, 0, 0),
        font=font(14),
        anchor="ma",
    )
    d.text(
        (left, top - 40),
        "Private text read back by OCR as the RGB resolution grows",
        fill=(0, 0, 0),
        font=font(16),
    )
    d.text(
        (left, top - 18),
        "share of the strings read exactly / character similarity",
        fill=(60, 60, 60),
        font=font(13),
    )
    d.line((left, py(0.5), W - right, py(0.5)), fill=(150, 150, 150), width=1)
    d.text((W - right - 4, py(0.5) - 3), "50%", fill=(120, 120, 120), font=font(12), anchor="rb")

    def series(pts, colour, dashed: bool, marker: str) -> None:
        xy = [(px(x), py(y)) for x, y in pts]
        for a, b in zip(xy, xy[1:], strict=False):
            if dashed:
                n = max(int(math.dist(a, b) // 8), 1)
                for k in range(0, n, 2):
                    t0, t1 = k / n, min((k + 1) / n, 1)
                    d.line(
                        (
                            a[0] + (b[0] - a[0]) * t0,
                            a[1] + (b[1] - a[1]) * t0,
                            a[0] + (b[0] - a[0]) * t1,
                            a[1] + (b[1] - a[1]) * t1,
                        ),
                        fill=colour,
                        width=2,
                    )
            else:
                d.line((*a, *b), fill=colour, width=3)
        for x, y in xy:
            if marker == "o":
                d.ellipse((x - 5, y - 5, x + 5, y + 5), fill=colour)
            else:
                d.rectangle((x - 5, y - 5, x + 5, y + 5), fill=(255, 255, 255), outline=colour, width=2)

    blue, red = (31, 90, 180), (200, 50, 40)
    learned = [p for p in points if "learned_attacker" in p]
    series([(p["pixels_across_sheet"], p["exact"] / p["total"]) for p in points], blue, False, "o")
    series([(p["pixels_across_sheet"], p["box_similarity"]) for p in points], blue, True, "s")
    if learned:
        series(
            [(p["pixels_across_sheet"], p["learned_attacker"]["exact"] / p["total"]) for p in learned],
            red,
            False,
            "o",
        )
        series(
            [(p["pixels_across_sheet"], p["learned_attacker"]["box_similarity"]) for p in learned],
            red,
            True,
            "s",
        )
    summary = sweep_summary(sweep)
    if summary["first_over_half"]:
        h = next(p for p in points if p["resolution"] == summary["first_over_half"])
        x = px(h["pixels_across_sheet"])
        d.line((x, top, x, H - bottom), fill=(40, 140, 60), width=2)
        side, anchor = (x - 8, "ra") if x > left + 0.6 * (W - left - right) else (x + 8, "la")
        for k, text in enumerate((f"exact > 50% from {h['resolution']}", f"({_pct(h)} strings, plain)")):
            at = (side, py(0.78) + 16 * k)
            d.rectangle(d.textbbox(at, text, font=font(13), anchor=anchor), fill=(255, 255, 255))
            d.text(at, text, fill=(40, 140, 60), font=font(13), anchor=anchor)
    robot = next((p for p in points if p["resolution"] == "16x12"), None)
    if robot is not None:
        x, y = px(robot["pixels_across_sheet"]), py(robot["exact"] / robot["total"])
        d.ellipse((x - 11, y - 11, x + 11, y + 11), outline=(0, 0, 0), width=2)
        d.text((x + 14, y - 40), "16x12: the robot", fill=(0, 0, 0), font=font(13))
        d.text((x + 14, y - 24), f"{_pct(robot)} exact", fill=(0, 0, 0), font=font(13))
    legend = [
        (blue, False, "o", "plain (area-integrated, bicubic): exact recovery"),
        (blue, True, "s", "plain: character similarity in the known text boxes"),
    ]
    if learned:
        legend += [
            (red, False, "o", "learned attacker: exact recovery"),
            (red, True, "s", "learned attacker: character similarity in the known boxes"),
        ]
    lx, ly = left + 14, top + 60
    width = max(d.textlength(t, font=font(12)) for *_, t in legend) + 56
    d.rectangle(
        (lx - 6, ly - 8, lx + width, ly + 18 * len(legend) - 2), fill=(255, 255, 255), outline=(180, 180, 180)
    )
    for k, (colour, dashed, marker, text) in enumerate(legend):
        y = ly + 18 * k + 4
        if dashed:
            for s in range(0, 36, 12):
                d.line((lx + s, y, lx + s + 6, y), fill=colour, width=2)
        else:
            d.line((lx, y, lx + 36, y), fill=colour, width=3)
        if marker == "o":
            d.ellipse((lx + 14, y - 4, lx + 22, y + 4), fill=colour)
        else:
            d.rectangle((lx + 14, y - 4, lx + 22, y + 4), fill=(255, 255, 255), outline=colour, width=2)
        d.text((lx + 46, y), text, fill=(0, 0, 0), font=font(12), anchor="lm")
    return np.asarray(img)
