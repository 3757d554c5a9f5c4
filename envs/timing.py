"""Where a mission's time goes: exclusive wall time per named stage (timing only, never a
decision: a mission's results do not depend on it)."""

from __future__ import annotations

import contextlib
import time
from collections import defaultdict

#: the stages of a mission, as ``privnav bench mission`` reports them
STAGES = ("render", "2d", "integrate", "refine", "navmap", "plan", "follow", "other")


class StageClock:
    """``with clock("render"): ...`` adds the block's time to the stage, less the time of the
    stages opened inside it (so nested stages never count twice)."""

    def __init__(self) -> None:
        self.totals: dict[str, float] = defaultdict(float)
        self._stack: list[list] = []
        self._start = time.perf_counter()

    @contextlib.contextmanager
    def __call__(self, stage: str):
        now = time.perf_counter()
        if self._stack:  # pause the enclosing stage
            self.totals[self._stack[-1][0]] += now - self._stack[-1][1]
        self._stack.append([stage, now])
        try:
            yield
        finally:
            now = time.perf_counter()
            name, since = self._stack.pop()
            self.totals[name] += now - since
            if self._stack:
                self._stack[-1][1] = now

    def split(self, plan_s: float = 0.0) -> dict[str, float]:
        """Seconds per stage of ``STAGES``; ``plan_s`` (measured by the planner inside
        ``follow``) is moved from ``follow`` to ``plan``, and ``other`` is the rest."""
        total = time.perf_counter() - self._start
        out = {s: float(self.totals.get(s, 0.0)) for s in STAGES if s != "other"}
        out["plan"] += plan_s
        out["follow"] = max(0.0, out["follow"] - plan_s)
        out["other"] = max(0.0, total - sum(out.values()))
        return {k: round(v, 3) for k, v in out.items()}
