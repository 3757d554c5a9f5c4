"""A reviewer's own scorer for docs/results/review_r27_fresh (round 27), sharing no code with
envs.scoring: a candidate is right if its stop lies within 1.0 m of the footprint of an
unclaimed object of its class (the nearest one is claimed); recall is instances claimed over
the targeted instances present. `python docs/results/review_r27_fresh/score.py [RECORDS]` from
the repo (default: round 27's records beside this file; round 28's fresh check passes
docs/results/review_r28_fresh/*.results.jsonl.gz)."""

import gzip
import json
import sys
from collections import Counter
from pathlib import Path

from shapely.geometry import Point

from sim.scenes import scene_for_seed

TARGETS = ("chair", "sofa", "table", "bed", "toilet", "door")
RECORDS = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).with_name("results.jsonl.gz")


def main() -> None:
    total = Counter()
    with gzip.open(RECORDS, "rt") as f:
        records = [json.loads(line) for line in f]
    for r in records:
        seed = int(r["scene"].split(":")[1])
        truth = [o for o in scene_for_seed(seed).objects if o.category in TARGETS]
        claimed, right = set(), 0
        for c in r["candidates"]:
            stop = Point(c["stop"][0], c["stop"][1])
            near = [
                (o.footprint().distance(stop), o.instance_id)
                for o in truth
                if o.category == c["class"] and o.instance_id not in claimed
            ]
            near = [n for n in near if n[0] <= 1.0]
            if near:
                claimed.add(min(near)[1])
                right += 1
            elif c["valid"]:
                print(f"  {seed}: {c['class']} at {c['stop'][:2]}: the record's valid, not mine")
            if near and not c["valid"]:
                print(f"  {seed}: {c['class']} at {c['stop'][:2]}: mine, not the record's ({c['verdict']})")
        n = len(r["candidates"])
        print(f"{seed}: record {r['grounding_precision']:.3f} / {r['grounding_recall']:.3f}; "
              f"mine {right}/{n} / {len(claimed)}/{len(truth)}")  # fmt: skip
        total.update(right=right, n=n, claimed=len(claimed), truth=len(truth))
    print(f"total mine: precision {total['right']}/{total['n']}, recall {total['claimed']}/{total['truth']}")


if __name__ == "__main__":
    main()
