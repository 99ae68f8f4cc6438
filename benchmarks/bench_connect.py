"""The local planner's connection costing, per connection: one at a time (``_connect``, OMPL's
motion cost and validity callbacks), in batches (``connect_many``, the route polish and
refinement) and from prepared primitives (``connect_primitives``, the lattice search), and
the candidate words alone (``words``: the Dubins words at every radius).

Random pose pairs (seeded; ends up to 4 m apart in x and y, any headings) on each map, the
same pairs for every measurement; the best of ``--repeat`` passes, in CPU time (on a shared
machine the wall clock measures the load). Compare two checkouts in
one run with ``bench_against.py --baseline DIR bench_connect.py``.

Usage::

    python3 benchmarks/bench_connect.py [--maps outdoor,lab] [--pairs 300] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import random
import time

import _checkout  # noqa: F401  (this checkout first on the path)

from skidsteer.model import vehicle
from skidsteer.planner.search.local import LocalPlanner
from skidsteer.planner.search.plan import arc_model
from skidsteer.planner.world.maps import load_map


def _pairs(m, n: int, seed: int) -> list:
    rng = random.Random(seed)
    x0, y0, x1, y1 = m.bounds
    out = []
    for _ in range(n):
        a = (rng.uniform(x0, x1), rng.uniform(y0, y1), rng.uniform(-math.pi, math.pi))
        out.append((a, (a[0] + rng.uniform(-4, 4), a[1] + rng.uniform(-4, 4), rng.uniform(-math.pi, math.pi))))
    return out


def _best_us(fn, n: int, repeat: int) -> float:
    best = math.inf
    for _ in range(repeat):
        t = time.process_time()
        fn()
        best = min(best, time.process_time() - t)
    return 1e6 * best / n


def measure(name: str, objective: str, pairs: int, repeat: int) -> dict:
    """Microseconds per connection of each way of costing, on one map and objective."""
    m = load_map(name)
    lp = LocalPlanner(arc_model(vehicle(m.vehicle_name), m), objective)
    qs = _pairs(m, pairs, 1)
    batches = [qs[i:i + 16] for i in range(0, len(qs), 16)]
    heading = 0.3
    rel = [((b[0] - a[0], b[1] - a[1], heading + b[2] - a[2])) for a, b in qs[:16]]
    prim = lp.primitives(heading, [(b, lp.words((0.0, 0.0, heading), b)) for b in rel])
    starts = [a[:2] for a, _ in qs]
    return {
        "words_us": _best_us(lambda: [lp.words(a, b) for a, b in qs], len(qs), repeat),
        "single_us": _best_us(lambda: [lp._connect(a, b) for a, b in qs], len(qs), repeat),
        "batch16_us": _best_us(lambda: [lp.connect_many([(a, b, None) for a, b in bt]) for bt in batches], len(qs), repeat),
        "primitives_us": _best_us(lambda: [lp.connect_primitives(prim, x, y) for x, y in starts], len(starts) * len(rel), repeat),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", default="outdoor,lab")
    ap.add_argument("--objectives", default="energy,time")
    ap.add_argument("--pairs", type=int, default=300)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    report = {f"{name}.{obj}": measure(name, obj, a.pairs, a.repeat) for name in a.maps.split(",") for obj in a.objectives.split(",")}
    if a.json:
        print(json.dumps(report, indent=1))
        return 0
    for key, row in report.items():
        print(f"{key:16s} " + "  ".join(f"{k} {v:8.1f}" for k, v in row.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
