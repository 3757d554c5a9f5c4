"""Independent 2D segmentation scorer (reviewer). Shares no metric code with privnav.

Usage: python eval.py DATA_DIR [DATA_DIR ...] [--models ours,depth_only,rgbd_fusion]
       [--limit N] [--out f.json]
"""

import argparse
import json
import sys
import time

import numpy as np
import torch

from perception.datasets import FrameDataset
from perception.models import resolve

C = 20
IGNORE = 255
NAMES = (
    "wall floor cabinet bed chair sofa table door window bookshelf picture counter desk "
    "curtain refrigerator shower_curtain toilet sink bathtub otherfurniture"
).split()


def confusion(gt, pred):
    """rows = ground truth, cols = prediction; ignore pixels dropped."""
    keep = gt != IGNORE
    g = gt[keep].astype(np.int64)
    p = pred[keep].astype(np.int64)
    assert g.max(initial=0) < C and p.max(initial=0) < C
    return np.bincount(g * C + p, minlength=C * C).reshape(C, C)


def scores(cm):
    tp = np.diag(cm).astype(np.float64)
    gt_n = cm.sum(1).astype(np.float64)
    pr_n = cm.sum(0).astype(np.float64)
    union = gt_n + pr_n - tp
    iou = np.full(C, np.nan)
    ok = union > 0
    iou[ok] = tp[ok] / union[ok]
    present = gt_n > 0
    return {
        "miou": float(np.nanmean(iou) * 100),
        "miou_gt_present": float(np.mean(iou[present]) * 100),
        "pixel_acc": float(tp.sum() / cm.sum() * 100),
        "n_classes_union": int(ok.sum()),
        "n_classes_gt": int(present.sum()),
        "per_class_iou": {
            NAMES[c]: (None if np.isnan(iou[c]) else round(float(iou[c]) * 100, 2)) for c in range(C)
        },
        "gt_pixels": {NAMES[c]: int(gt_n[c]) for c in range(C)},
        "pred_pixels": {NAMES[c]: int(pr_n[c]) for c in range(C)},
        "pred_not_in_gt": [NAMES[c] for c in range(C) if pr_n[c] > 0 and gt_n[c] == 0],
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("data", nargs="+")
    ap.add_argument("--models", default="ours,depth_only,rgbd_fusion")
    ap.add_argument("--limit", type=int, default=0)
    ap.add_argument("--out", default=None)
    ap.add_argument("--cms", default=None, help="npz of per-frame confusion matrices")
    a = ap.parse_args()
    torch.set_num_threads(1)
    result = {}
    cms_all = {}
    for name in a.models.split(","):
        model, meta, feed_hr = resolve(name)
        assert not feed_hr, name
        model.eval()
        for d in a.data:
            ds = FrameDataset(d)
            n = len(ds) if a.limit <= 0 else min(a.limit, len(ds))
            cm = np.zeros((C, C), np.int64)
            per_frame = []
            frame_cms, seeds = [], []
            t0 = time.time()
            with torch.no_grad():
                for i in range(n):
                    fr = ds[i]
                    depth, rgb, lab = fr["depth"], fr["rgb_ulr"], fr["label"]
                    assert depth.shape == (480, 640) and rgb.shape == (12, 16, 3) and lab.shape == (480, 640)
                    probs, _ = model.predict(depth, rgb)
                    assert probs.shape == (C, 480, 640), probs.shape
                    pred = np.argmax(probs, axis=0)
                    fcm = confusion(lab, pred)
                    cm += fcm
                    frame_cms.append(fcm)
                    seeds.append(fr["scene_seed"])
                    per_frame.append(scores(fcm)["miou"] if fcm.sum() else float("nan"))
            s = scores(cm)
            tag = name + ("_shifted" if "shifted" in d else "_classic")
            cms_all[tag] = np.stack(frame_cms)
            cms_all[tag + "_seeds"] = np.array(seeds)
            s["frames"] = n
            s["mean_per_frame_miou"] = float(np.nanmean(per_frame))
            s["seconds"] = round(time.time() - t0, 1)
            result[f"{name}@{d}"] = s
            print(
                f"{name:12s} {d:40s} n={n:4d} mIoU={s['miou']:.2f} "
                f"mIoU(gt-present)={s['miou_gt_present']:.2f} "
                f"pixacc={s['pixel_acc']:.2f} frame-avg={s['mean_per_frame_miou']:.2f} "
                f"pred_not_in_gt={s['pred_not_in_gt']}",
                flush=True,
            )
    if a.cms:
        np.savez_compressed(a.cms, **cms_all)
    if a.out:
        with open(a.out, "w") as f:
            json.dump(result, f, indent=1)


if __name__ == "__main__":
    sys.exit(main())
