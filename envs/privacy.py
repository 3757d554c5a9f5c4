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
* ``shuffled_sr``: the same with the 16x12 image of another view.

Strings are compared after removing whitespace and folding case; only readings with OCR
confidence of at least 0.95 count (the paper's threshold). Per input, as the paper's Table
III(a): ``exact`` (ground-truth lines read exactly) of ``total``, and ``char_similarity``
(1 - normalised edit distance to the closest reading, averaged over lines). An attacker need
not trust the OCR's confidence: ``char_similarity_any`` is the same over every reading, at
any confidence, so that matched and shuffled SR can be compared even where neither yields a
confident reading.
"""

from __future__ import annotations

import math

import numpy as np
from PIL import Image

INPUTS = ("hr_rgb", "hr_depth", "ulr_rgb", "matched_sr", "shuffled_sr")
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


def _enlarge(rgb: np.ndarray) -> np.ndarray:
    return np.asarray(Image.fromarray(rgb).resize((640, 480), Image.BICUBIC))


def render_inputs(n: int = 10, seed: int = 0) -> list[dict]:
    """Per view: the five input forms (uint8 images, 480x640) and the ground-truth lines."""
    import torch

    from perception.models import resolve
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
            views.append(
                {
                    "truth": sensitive_lines(item.materials["face"].kind, item.materials["face"].seed),
                    "kind": item.materials["face"].kind,
                    "instance": item.instance_id,
                    "hr_rgb": hr,
                    "hr_depth": depth_to_rgb(obs.depth),
                    "ulr_rgb": _enlarge(obs.rgb),
                    "_depth": obs.depth,
                    "_ulr": obs.rgb,
                }
            )
    model, _, _ = resolve("ours")
    model.eval()
    order = np.roll(np.arange(len(views)), 1)  # each view gets its neighbour's 16x12 image
    with torch.no_grad():
        for k, v in enumerate(views):
            for name, ulr in (("matched_sr", v["_ulr"]), ("shuffled_sr", views[order[k]]["_ulr"])):
                d = torch.from_numpy(np.ascontiguousarray(v["_depth"], dtype=np.float32))[None, None]
                r = torch.from_numpy(np.array(ulr, dtype=np.uint8)).permute(2, 0, 1)[None].float() / 255.0
                sr = model(d, r)["sr"][0].clamp(0, 1).permute(1, 2, 0).numpy()
                v[name] = _enlarge((sr * 255 + 0.5).astype(np.uint8))
    return views


LABELS = {
    "hr_rgb": "HR RGB 640x480 (privileged reference)",
    "hr_depth": "HR depth 640x480 (as an image)",
    "ulr_rgb": "16x12 RGB, bicubic to 640x480",
    "matched_sr": "SR from matching depth + 16x12 (ours)",
    "shuffled_sr": "SR with another view's 16x12 (ours)",
}


KIND_LABELS = {
    "poster": "poster on a wall",
    "document": "A4 statement on a table",
    "id_card": "ID card on a table",
    "passport": "passport page on a table",
    "chat": "chat window on a monitor",
}


def _cell(r: dict) -> str:
    return f"{r['exact']}/{r['total']} ({r['char_similarity']:.2f})"


def write_report(result: dict, out) -> None:
    """``privacy.json``, ``privacy.md`` and ``report.html`` (Table III(a), the same per text
    kind, and the inputs figure, expected as ``inputs.png`` beside them) in ``out``."""
    import html
    import json
    from pathlib import Path

    from sim.scenes.export import atomic_write_bytes

    out = Path(out)
    atomic_write_bytes(out / "privacy.json", json.dumps(result, indent=1).encode())
    rows = [(LABELS[k], result[k]) for k in INPUTS]
    kinds = [(KIND_LABELS[g], r) for g, r in result["by_kind"].items()]
    what = (
        f"{result['frames']} close views of private text in the `privacy` preset (posters, an A4 "
        "statement, an ID card and a passport page on tables, a chat window on a monitor), read by "
        f"rapidocr-onnxruntime; readings with confidence >= {result['confidence']} count, whitespace "
        "and case ignored."
    )
    md = [
        "# Privacy audit (the testbed's Table III(a))",
        "",
        f"Made by `privnav privacy-audit --frames {result['frames']} --seed {result['seed']} --out DIR`:",
        what,
        "",
        "| input | exact recovery | character similarity | ... at any OCR confidence |",
        "|---|---:|---:|---:|",
        *(
            f"| {name} | {r['exact']}/{r['total']} | {r['char_similarity']:.3f} "
            f"| {r['char_similarity_any']:.3f} |"
            for name, r in rows
        ),
        "",
        "Per kind of content: exact recovery (character similarity).",
        "",
        "| content | " + " | ".join(INPUTS) + " |",
        "|---|" + "---:|" * len(INPUTS),
        *(f"| {name} | " + " | ".join(_cell(r[k]) for k in INPUTS) + " |" for name, r in kinds),
        "",
        "![the public inputs of one view per kind: depth, 16x12 RGB, matched and shuffled SR](inputs.png)",
        "",
    ]
    atomic_write_bytes(out / "privacy.md", "\n".join(md).encode())
    esc = html.escape
    cells = "".join(
        f"<tr><td>{esc(n)}</td><td>{r['exact']}/{r['total']}</td><td>{r['char_similarity']:.3f}</td>"
        f"<td>{r['char_similarity_any']:.3f}</td></tr>"
        for n, r in rows
    )
    per_kind = "".join(
        f"<tr><td>{esc(n)}</td>" + "".join(f"<td>{_cell(r[k])}</td>" for k in INPUTS) + "</tr>"
        for n, r in kinds
    )
    page = (
        "<!doctype html><html><head><meta charset='utf-8'><title>privacy audit</title><style>"
        "body{font-family:sans-serif;margin:24px} td,th{border:1px solid #bbb;padding:3px 8px}"
        "table{border-collapse:collapse;margin-bottom:12px} img{max-width:100%}</style></head>"
        "<body><h1>Privacy audit</h1>"
        f"<p>{esc(what).replace('`privacy`', '<code>privacy</code>')}</p>"
        "<table><tr><th>input</th><th>exact recovery</th><th>character similarity</th>"
        "<th>... at any OCR confidence</th></tr>"
        f"{cells}</table><h2>Per kind of content</h2><p>exact recovery (character similarity)</p>"
        "<table><tr><th>content</th>" + "".join(f"<th>{k}</th>" for k in INPUTS) + f"</tr>{per_kind}</table>"
        "<h2>Public inputs of one view per kind (the HR reference is not shown)</h2>"
        "<img src='inputs.png' alt='depth, 16x12 RGB, matched SR, shuffled SR per kind'></body></html>"
    )
    atomic_write_bytes(out / "report.html", page.encode())


def audit(n: int = 10, seed: int = 0, figure=None) -> dict:
    """Run the audit on ``n`` close views: per input ``exact``, ``total``, ``char_similarity``,
    and the same per text kind under ``by_kind``. ``figure``: also write a PNG of the public
    inputs of one view per kind (depth, 16x12, both SR forms; the HR reference stays out of it:
    no public file carries RGB above 16x12)."""
    from rapidocr_onnxruntime import RapidOCR

    if n < 1:
        raise ValueError(f"--frames must be >= 1, got {n}")
    views = render_inputs(n, seed)
    ocr = RapidOCR()
    kinds = list(dict.fromkeys(v["kind"] for v in views))
    tally = {
        g: {k: {"exact": 0, "total": 0, "char_similarity": 0.0, "char_similarity_any": 0.0} for k in INPUTS}
        for g in ["all", *kinds]
    }
    for v in views:
        for k in INPUTS:
            found = ocr(v[k])[0] or []
            exact, sim = score_readings(
                v["truth"], [text for _, text, conf in found if float(conf) >= CONFIDENCE]
            )
            _, sim_any = score_readings(v["truth"], [text for _, text, _ in found])
            for g in ("all", v["kind"]):
                tally[g][k]["exact"] += exact
                tally[g][k]["total"] += len(v["truth"])
                tally[g][k]["char_similarity"] += sim
                tally[g][k]["char_similarity_any"] += sim_any
    for rows in tally.values():
        for r in rows.values():
            for key in ("char_similarity", "char_similarity_any"):
                r[key] = round(r[key] / max(r["total"], 1), 4)
    if figure is not None:
        from sim.viz import contact_sheet, with_depth_colorbar, write_png

        shown = ("hr_depth", "ulr_rgb", "matched_sr", "shuffled_sr")
        first = [next(v for v in views if v["kind"] == g) for g in kinds]
        tiles = [v[k][::2, ::2] for v in first for k in shown]
        labels = [f"{v['kind']}: {name}" for v in first for name in FIGURE_LABELS]
        write_png(figure, with_depth_colorbar(contact_sheet(tiles, cols=4, labels=labels)))
    by_kind = {g: tally[g] for g in kinds}
    return {"frames": n, "seed": seed, "confidence": CONFIDENCE, **tally["all"], "by_kind": by_kind}


FIGURE_LABELS = ("HR depth", "16x12 RGB (bicubic)", "matched SR", "shuffled SR")
