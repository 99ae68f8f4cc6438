"""Regenerate the broken-log fixtures from a clean excerpt (run from this directory).

Each file breaks one rule of ``shared/spec/measurement-log.md``; ``tests/model/measurement/test_logs.py``
and ``tests/cli/test_compare_cli.py`` check the documented refusal or repair of each.
The clean base is 4 s (200 rows at 50 Hz) of a closed-loop run of a Pioneer 3-AT: a
straight ramp to 0.4 m/s, then a left arc, with signed currents, voltages, pose and pitch.
"""

import csv
import math

import numpy as np

from skidsteer.model import params as P
from skidsteer.model.programs import Program, Segment
from skidsteer.model.simulate import simulate

HEAD = ["t", "omega_l", "omega_r", "i_l", "i_r", "u_l", "u_r", "cmd_v", "cmd_radius", "x", "y", "heading", "pitch"]
META = "# vehicle: pioneer3at\n# terrain: vinyl\n# rate_hz: 50\n# source: tests/data/badlogs/make_badlogs.py\n"


def base():
    v, t = P.vehicle("pioneer3at"), P.terrain("vinyl")
    prog = Program("base", (Segment(1.5, 0.4, math.inf), Segment(2.5, 0.4, 0.8)), 1.0)
    s = simulate(v, t, prog, rate_hz=50.0)
    rows = np.column_stack([s.t, s.omega_l, s.omega_r, s.i_l, s.i_r, s.u_l, s.u_r, s.cmd_v, s.cmd_radius, s.x, s.y, s.heading, s.pitch])
    return rows[:200]


def write(name, rows, head=HEAD, meta=META, fmt=lambda x: f"{x:.6g}"):
    with open(name, "w", newline="") as fh:
        fh.write(meta)
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(head)
        for r in rows:
            w.writerow([c if isinstance(c, str) else fmt(c) for c in r])


def main():
    b = base()
    write("clean.csv", b)
    # missing column: no i_r
    k = HEAD.index("i_r")
    write("missing_column.csv", np.delete(b, k, axis=1), [h for h in HEAD if h != "i_r"])
    # text in a number column: row 50 has "n/a" in omega_l ... and "1,2" style text
    rows = [list(r) for r in b]
    rows[49][1] = "fast"
    write("text_in_number.csv", rows)
    # unsorted time: rows 80 and 81 swapped
    u = b.copy()
    u[[80, 81]] = u[[81, 80]]
    write("unsorted_time.csv", u)
    # repeated time: rows 30 and 120 duplicated (exact copies), row 60 repeats t with other values
    r = list(b)
    dup = b[60].copy()
    dup[3] += 0.5
    r = r[:31] + [b[30]] + r[31:61] + [dup] + r[61:121] + [b[120]] + r[121:]
    write("repeated_time.csv", np.array(r))
    # NaN runs: rows 40-44 empty i_l, rows 150-152 NaN omega_r, row 100 empty u_l (optional)
    rows = [list(x) for x in b]
    for j in range(40, 45):
        rows[j][3] = ""
    for j in range(150, 153):
        rows[j][2] = "NaN"
    rows[100][5] = ""
    write("nan_runs.csv", rows)
    # heading in degrees
    d = b.copy()
    d[:, HEAD.index("heading")] = np.degrees(d[:, HEAD.index("heading")]) + 90.0  # starts facing north
    write("heading_degrees.csv", d)
    # rpm wheel speeds
    q = b.copy()
    for c in ("omega_l", "omega_r"):
        q[:, HEAD.index(c)] *= 60.0 / (2 * math.pi)
    write("rpm_wheels.csv", q)
    # wrong current sign (both sides: the logger's convention is the opposite)
    s = b.copy()
    s[:, HEAD.index("i_l")] *= -1
    s[:, HEAD.index("i_r")] *= -1
    write("wrong_current_sign.csv", s)
    # a magnitude log with a negative value
    m = b.copy()
    m[:, 3] = np.abs(m[:, 3])
    m[:, 4] = np.abs(m[:, 4])
    m[70, 4] = -0.2
    write("magnitude_negative.csv", m, meta=META + "# current: magnitude\n")
    # empty file
    open("empty.csv", "w").close()
    # metadata and header only
    with open("header_only.csv", "w") as fh:
        fh.write(META + ",".join(HEAD) + "\n")


if __name__ == "__main__":
    main()
