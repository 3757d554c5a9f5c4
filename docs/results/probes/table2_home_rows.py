"""A probe, not part of privnav: Table II of the home set on the current code, every row but
rgbd_fusion_hr (whose checkpoint is still training):
`python docs/results/probes/table2_home_rows.py OUT.json`."""

import json
import sys
import time
from pathlib import Path

from perception.evaluate3d import ABLATION_ROWS, TABLE_ROWS, evaluate_rows

rows = [r for r in dict.fromkeys(TABLE_ROWS + ABLATION_ROWS) if r[1] != "rgbd_fusion_hr"]
t = time.time()
out = evaluate_rows(
    rows, list(range(2000, 2012)), style="home", models_dir=Path("assets/models"), progress=False
)
json.dump({"seconds": round(time.time() - t), "rows": out}, open(sys.argv[1], "w"), indent=1, default=float)
print("done", round(time.time() - t))
