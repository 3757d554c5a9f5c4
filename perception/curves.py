"""Training curves of ``train2d`` runs, side by side (``privnav curves2d``).

Each run's ``log.csv`` holds one row per epoch: the losses, the validation mIoU and the
learning rate. The figure overlays the runs' validation mIoU and training segmentation loss
per epoch (the term every model has: those with an SR branch weigh it by ``ss_weight`` in
their total) and marks where the plateau schedule cut the rate, so that two recipes on the
same data can be compared epoch by epoch, and a plateau read off the curve rather than off a
fixed count.
"""

from __future__ import annotations

import csv
from pathlib import Path

REQUIRED = ("epoch", "val_miou", "loss_ss", "lr")


def read_log(run: Path) -> list[dict]:
    """The rows of a run's ``log.csv`` (``run`` a run folder or the file itself), as floats;
    ValueError if it is missing, empty or lacks ``REQUIRED`` (a run without ``--val``)."""
    path = run / "log.csv" if run.is_dir() else run
    if not path.is_file():
        raise ValueError(f"{run}: no train2d log.csv there")
    with path.open() as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ValueError(f"{path}: no epoch logged yet")
    missing = [k for k in REQUIRED if k not in rows[0] or rows[0][k] in ("", None)]
    if missing:
        raise ValueError(f"{path}: lacks {', '.join(missing)} (a run trained without --val has no curve)")
    return [{k: float(v) for k, v in r.items() if v not in ("", None)} for r in rows]


def summarise(rows: list[dict]) -> dict:
    """A run's epochs, the epoch ``best.pt`` holds (the last rise of validation mIoU by more
    than the plateau schedule's ``MIN_GAIN``: what ``export2d`` ships) and its mIoU, the last
    epoch's, and the epochs whose rate was cut."""
    from perception.train import Plateau

    kept = Plateau()  # the schedule's own rule for what counts as a rise (never told to stop)
    for r in rows:
        kept.update(r["val_miou"], int(r["epoch"]), patience=len(rows) + 1)
    drops = [int(b["epoch"]) for a, b in zip(rows, rows[1:], strict=False) if b["lr"] < a["lr"] * 0.99]
    return {
        "epochs": len(rows),
        "best_val_miou": round(kept.best, 4),
        "best_epoch": kept.best_epoch,
        "last_val_miou": round(rows[-1]["val_miou"], 4),
        "rate_cut_at": drops,
    }


def plot_curves(runs: list[Path], out: Path, labels: list[str] | None = None) -> dict:
    """Overlay the runs' validation mIoU and training loss per epoch in ``out`` (PNG); returns
    each run's ``summarise``. Every run is read before anything is written."""
    if not runs:
        raise ValueError("give at least one run")
    labels = labels or [Path(r).name if Path(r).is_dir() else Path(r).parent.name for r in runs]
    if len(labels) != len(runs):
        raise ValueError(f"{len(labels)} labels for {len(runs)} runs")
    logs = [read_log(Path(r)) for r in runs]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    summary = {}
    for label, rows in zip(labels, logs, strict=True):
        epochs = [r["epoch"] for r in rows]
        (line,) = top.plot(epochs, [100 * r["val_miou"] for r in rows], marker=".", label=label)
        bottom.plot(epochs, [r["loss_ss"] for r in rows], color=line.get_color(), label=label)
        s = summary[label] = summarise(rows)
        for e in s["rate_cut_at"]:  # where the plateau schedule cut the rate
            top.axvline(e, color=line.get_color(), alpha=0.3, linestyle=":")
    top.set_ylabel("validation mIoU (%)")
    top.grid(alpha=0.3)
    top.legend(loc="lower right", fontsize=8)
    top.set_title("train2d: validation mIoU and training loss per epoch (dotted: rate cut)")
    # the segmentation term, which every model has (the totals weigh it differently)
    bottom.set_ylabel("training segmentation loss")
    bottom.set_xlabel("epoch")
    bottom.grid(alpha=0.3)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return {"out": str(out), "runs": summary}
