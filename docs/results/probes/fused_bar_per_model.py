"""What one pooled fused bar costs each baseline, on validation (round 25).

`privnav choose-confidence` chooses one bar per mapping, pooled over the models that use it:
the three baselines share the fused bar. This replays the bar-free validation sweep of the
plateau-recipe baselines (docs/results/records/val_bar0_r24_baselines.*) per model, at the
shipped pooled bar and at the bar the same chooser gives that model's missions alone, and
prints both scores:
`python docs/results/probes/fused_bar_per_model.py > docs/results/fused_bar_per_model_r25.json`.
"""

from __future__ import annotations

import gzip
import json
from pathlib import Path

from envs.mission import confidence_bars
from envs.tuning import choose_min_confidence, replay

RECORDS = Path(__file__).resolve().parents[1] / "records"


def main() -> dict:
    """Per baseline: grounding precision, recall and F1 at the pooled bar and at its own."""
    run = json.loads((RECORDS / "val_bar0_r24_baselines.run.json").read_text())
    keys = {m if isinstance(m, str) else m["key"] for m in run["missions"]}
    with gzip.open(RECORDS / "val_bar0_r24_baselines.results.jsonl.gz", "rt") as f:
        results = [r for r in map(json.loads, f) if r["key"] in keys]
    out = {"scenes": "validation 1000-1023", "missions": len(results), "models": {}}
    for model in sorted({r["perception"] for r in results}):
        mine = [r for r in results if r["perception"] == model]
        gt = sum(c["gt"] for r in mine for c in r["per_class"].values())
        counts = [replay(r, confidence_bars("assets/models/classic")["fused"]) for r in mine]
        gen, valid, claimed = (sum(v) for v in zip(*counts, strict=True))
        p, rec = valid / gen, claimed / gt
        own = choose_min_confidence(mine)["mappings"]["fused"]
        out["models"][model] = {
            "pooled_bar": {"precision": p, "recall": rec, "f1": 2 * p * rec / (p + rec)},
            "own_bar": {k: own["chosen_score"][k] for k in ("precision", "recall", "f1")},
            "own_chosen": own["chosen"],
        }
    return out


if __name__ == "__main__":
    print(json.dumps(main(), indent=1))
