"""The privacy audit (``privnav privacy-audit``): what an attacker reads back from each input.

Close views of posters with private text (``sim.scenes.catalog.poster``; the ``privacy``
preset hangs four) are rendered and an OCR engine (rapidocr-onnxruntime: PP-OCR detection
and recognition models inside the wheel, offline, CPU) reads each input form:

* ``hr_rgb``: the privileged 640x480 RGB, the reference that shows the attack works;
* ``hr_depth``: the 640x480 depth as an 8-bit image;
* ``ulr_rgb``: the sensor's 16x12 RGB, bicubically enlarged to 640x480;
* ``matched_sr``: the ``ours`` model's super-resolved RGB from the matching depth and 16x12
  pair, enlarged to 640x480;
* ``shuffled_sr``: the same with the 16x12 image of another view.

Strings are compared after removing whitespace and folding case; only readings with OCR
confidence of at least 0.95 count (the paper's threshold). Per input, as the paper's Table
III(a): ``exact`` (ground-truth lines read exactly) of ``total``, and ``char_similarity``
(1 - normalised edit distance to the closest reading, averaged over lines).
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


def close_views(scene, n: int, rng: np.random.Generator) -> list[tuple[np.ndarray, int]]:
    """``n`` camera poses (4x4 camera-to-world) facing the scene's sensitive posters from 0.6
    to 0.9 m, with small offsets; and the poster instance each one shows."""
    from sim.world import BASE_TO_CAMERA

    posters = [o for o in scene.objects if o.params.get("sensitive")]
    if not posters:
        raise ValueError(
            "the scene has no sensitive posters: use the privacy preset or sensitive_posters > 0"
        )
    out = []
    for k in range(n):
        o = posters[k % len(posters)]
        normal = np.array([-math.sin(o.yaw), math.cos(o.yaw)])  # the panel's front is its +y
        centre = np.array([o.position[0], o.position[1], o.position[2] + o.size[2] / 2])
        d = rng.uniform(0.6, 0.9)
        side = np.array([normal[1], -normal[0]]) * rng.uniform(-0.05, 0.05)
        xy = centre[:2] + normal * d + side
        yaw = math.atan2(-normal[1], -normal[0]) + rng.normal(0.0, 0.05)
        c, s = math.cos(yaw), math.sin(yaw)
        pose = np.eye(4)
        pose[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ BASE_TO_CAMERA
        pose[:3, 3] = (xy[0], xy[1], centre[2] + rng.uniform(-0.03, 0.03))
        out.append((pose, o))
    return out


def _enlarge(rgb: np.ndarray) -> np.ndarray:
    return np.asarray(Image.fromarray(rgb).resize((640, 480), Image.BICUBIC))


def render_inputs(n: int = 8, seed: int = 0) -> list[dict]:
    """Per view: the five input forms (uint8 images, 480x640) and the ground-truth lines."""
    import torch

    from perception.models import resolve
    from sim.scenes import generate_from_seed, preset
    from sim.sensors import Sensor
    from sim.textures import sensitive_lines
    from sim.viz import depth_to_rgb
    from sim.world import World

    rng = np.random.default_rng(seed)
    scene = generate_from_seed(preset("privacy"), seed)
    world = World(scene)
    views = []
    with Sensor(world) as sensor:
        for pose, poster in close_views(scene, n, rng):
            obs = sensor.observe(pose)
            hr = sensor.privileged_ground_truth(pose).rgb_hr  # PRIVILEGED: the attack's reference
            views.append(
                {
                    "truth": sensitive_lines(poster.materials["face"].seed),
                    "instance": poster.instance_id,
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


def write_report(result: dict, out) -> None:
    """``privacy.json``, ``privacy.md`` and ``report.html`` (Table III(a) and the inputs figure,
    expected as ``inputs.png`` beside them) in ``out``."""
    import html
    import json
    from pathlib import Path

    from sim.scenes.export import atomic_write_bytes

    out = Path(out)
    atomic_write_bytes(out / "privacy.json", json.dumps(result, indent=1).encode())
    rows = [(LABELS[k], result[k]) for k in INPUTS]
    md = [
        "# Privacy audit (the testbed's Table III(a))",
        "",
        f"Made by `privnav privacy-audit --frames {result['frames']} --seed {result['seed']} --out DIR`: "
        f"{result['frames']} close views (0.6 to 0.9 m) of posters with private text (a name, an ID "
        "and an account number each) in the `privacy` preset, read by rapidocr-onnxruntime; readings "
        f"with confidence >= {result['confidence']} count, whitespace and case ignored.",
        "",
        "| input | exact recovery | character similarity |",
        "|---|---:|---:|",
    ]
    md += [f"| {name} | {r['exact']}/{r['total']} | {r['char_similarity']:.3f} |" for name, r in rows]
    md += ["", "![one view's public inputs: depth, 16x12 RGB, matched and shuffled SR](inputs.png)", ""]
    atomic_write_bytes(out / "privacy.md", "\n".join(md).encode())
    cells = "".join(
        f"<tr><td>{html.escape(n)}</td><td>{r['exact']}/{r['total']}</td><td>{r['char_similarity']:.3f}</td></tr>"
        for n, r in rows
    )
    page = (
        "<!doctype html><html><head><meta charset='utf-8'><title>privacy audit</title><style>"
        "body{font-family:sans-serif;margin:24px} td,th{border:1px solid #bbb;padding:3px 8px}"
        "table{border-collapse:collapse}</style></head><body><h1>Privacy audit</h1>"
        f"<p>{result['frames']} close views of private text; OCR confidence >= {result['confidence']}.</p>"
        "<table><tr><th>input</th><th>exact recovery</th><th>character similarity</th></tr>"
        f"{cells}</table><h2>Inputs of one view (the HR reference is not shown)</h2>"
        "<img src='inputs.png' alt='depth, 16x12 RGB, matched SR, shuffled SR'></body></html>"
    )
    atomic_write_bytes(out / "report.html", page.encode())


def audit(n: int = 8, seed: int = 0, figure=None) -> dict:
    """Run the audit on ``n`` close views; per input ``exact``, ``total``, ``char_similarity``.
    ``figure``: also write a PNG of one view's public inputs (depth, 16x12, both SR forms; the HR
    reference stays out of it: no public file carries RGB above 16x12)."""
    from rapidocr_onnxruntime import RapidOCR

    if n < 1:
        raise ValueError(f"--frames must be >= 1, got {n}")
    views = render_inputs(n, seed)
    ocr = RapidOCR()
    result = {k: {"exact": 0, "total": 0, "char_similarity": 0.0} for k in INPUTS}
    for v in views:
        for k in INPUTS:
            found, _ = ocr(v[k])
            readings = [text for _, text, conf in (found or []) if float(conf) >= CONFIDENCE]
            exact, sim = score_readings(v["truth"], readings)
            result[k]["exact"] += exact
            result[k]["total"] += len(v["truth"])
            result[k]["char_similarity"] += sim
    for k in INPUTS:
        result[k]["char_similarity"] = round(result[k]["char_similarity"] / max(result[k]["total"], 1), 4)
    if figure is not None:
        from sim.viz import contact_sheet, write_png

        v = views[0]
        shown = ("hr_depth", "ulr_rgb", "matched_sr", "shuffled_sr")
        labels = ["HR depth", "16x12 RGB (bicubic)", "matched SR", "shuffled SR"]
        write_png(figure, contact_sheet([v[k][::2, ::2] for k in shown], cols=4, labels=labels))
    return {"frames": n, "seed": seed, "confidence": CONFIDENCE, **result}
