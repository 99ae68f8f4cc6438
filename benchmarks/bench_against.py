"""Any of the benchmarks here, of this tree and of an older checkout, alternated in one run:
each numeric figure of their ``--json`` reports side by side with the ratio this / baseline.

Every run is its own process (``python3 benchmarks/NAME.py --json [ARGS]`` from the tree's
root); the trees alternate for ``--repeat`` rounds and the best of each figure is kept (the
least for times, the most for rates: a key ending in ``_s``, ``_ms``, ``_us`` or ``seconds``
is a time, one with ``per_s`` or ``rate`` a rate), so both see the same load.

Usage::

    git archive 3d4ec8a | tar -x -C /tmp/base
    python3 benchmarks/bench_against.py --baseline /tmp/base bench_model.py bench_profile.py [--repeat 2] [--args "--points 20000"]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]


def _leaves(doc: Any, path: str = "") -> dict[str, float]:
    if isinstance(doc, dict):
        return {k: v for key, val in doc.items() for k, v in _leaves(val, f"{path}.{key}" if path else str(key)).items()}
    if isinstance(doc, list):
        return {k: v for i, val in enumerate(doc) for k, v in _leaves(val, f"{path}[{i}]").items()}
    if isinstance(doc, (int, float)) and not isinstance(doc, bool):
        return {path: float(doc)}
    return {}


def _kind(key: str) -> str:
    k = key.lower().rsplit(".", 1)[-1]
    if "per_s" in k or "rate" in k or "speedup" in k or "speed_up" in k:
        return "rate"
    if k.endswith(("_s", "_ms", "_us", "seconds")):
        return "time"
    return "value"


def run(tree: Path, script: str, args: list[str]) -> dict[str, float]:
    env = dict(os.environ, PYTHONPATH=str(tree))
    p = subprocess.run([sys.executable, f"benchmarks/{script}", "--json", *args], cwd=tree, env=env, capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"{tree}/benchmarks/{script} exited {p.returncode}: {p.stderr.strip().splitlines()[-1:] or ''}")
    return _leaves(json.loads(p.stdout))


def best(a: dict[str, float] | None, b: dict[str, float]) -> dict[str, float]:
    if a is None:
        return b
    out = {}
    for k, v in b.items():
        if k not in a:
            out[k] = v
        elif _kind(k) == "time":
            out[k] = min(a[k], v)
        elif _kind(k) == "rate":
            out[k] = max(a[k], v)
        else:
            out[k] = v
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", type=Path, required=True)
    ap.add_argument("scripts", nargs="+", help="benchmark scripts in benchmarks/ (each must take --json)")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--args", default="", help="extra arguments for every script")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    extra = a.args.split()
    report: dict[str, Any] = {}
    for script in a.scripts:
        mine = base = None
        for _ in range(a.repeat):
            base = best(base, run(a.baseline.resolve(), script, extra))
            mine = best(mine, run(ROOT, script, extra))
        rows = {k: {"this": mine[k], "baseline": base[k], "ratio": (mine[k] / base[k] if base[k] else None), "kind": _kind(k)}
                for k in mine if k in base}
        report[script] = rows
    if a.json:
        print(json.dumps(report, indent=1))
        return 0
    for script, rows in report.items():
        print(script)
        for k, r in rows.items():
            ratio = "" if r["ratio"] is None else f"{r['ratio']:.3f}"
            print(f"  {k:60s} {r['this']:14.6g} {r['baseline']:14.6g}  this/baseline {ratio} ({r['kind']})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
