"""Put this checkout first on the import path, so a benchmark measures the code beside it.

``python3 benchmarks/bench_X.py`` puts only ``benchmarks/`` on the path; without this an
installed (possibly older) copy of skidsteer would be measured instead.
"""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
