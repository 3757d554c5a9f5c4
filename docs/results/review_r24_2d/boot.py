import numpy as np

z = np.load("cms.npz")


def miou(cm):
    tp = np.diag(cm).astype(float)
    u = cm.sum(0) + cm.sum(1) - tp
    return np.mean(tp[u > 0] / u[u > 0]) * 100


seeds = z["ours_classic_seeds"]
us = np.unique(seeds)
rng = np.random.default_rng(0)
for style in ("classic", "shifted"):
    per = {
        m: np.stack([z[f"{m}_{style}"][seeds == s].sum(0) for s in us])
        for m in ("ours", "depth_only", "rgbd_fusion")
    }
    print(style, "per-scene mIoU:")
    for m in per:
        print(" ", m, [round(miou(c), 1) for c in per[m]])
    for a, b in (("rgbd_fusion", "depth_only"), ("depth_only", "ours"), ("rgbd_fusion", "ours")):
        d = []
        for _ in range(2000):
            idx = rng.integers(0, len(us), len(us))
            d.append(miou(per[a][idx].sum(0)) - miou(per[b][idx].sum(0)))
        d = np.array(d)
        print(
            f"  {a}-{b}: {miou(per[a].sum(0)) - miou(per[b].sum(0)):+.2f}  95% scene-bootstrap "
            f"[{np.percentile(d, 2.5):+.2f},{np.percentile(d, 97.5):+.2f}]  P(<=0)={np.mean(d <= 0):.3f}"
        )
