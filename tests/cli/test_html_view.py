"""``--html`` of `plan`, `compare` and `diagnose`, loaded in headless Chromium: the page loads
with no console message and no request but its own file, draws one element per route segment
(residual window), and hovering one with a real mouse event shows that element's values as
the command's JSON report gives them.

Needs Debian's ``chromium`` (``apt-get install -y --no-install-recommends chromium``;
``.ci/run`` installs it). Without it these tests skip locally and fail under ``CI=true``.
One browser serves the whole module; each command runs once (module fixtures).
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import re
from pathlib import Path

import pytest
from headless_chromium import Browser, find_chromium

from skidsteer.cli import main

BAD = Path(__file__).resolve().parents[1] / "data" / "badlogs"

# a point of the element (a path: the one nearest half way along it that no other element
# covers; a rectangle: its centre) in viewport px, after scrolling it into view, and whether
# the mouse there is on it
POINT = """(id => {
  const e = document.getElementById(id);
  e.scrollIntoView({block: "center", inline: "center"});
  if (e.tagName !== "path") { const r = e.getBoundingClientRect(), x = r.x + r.width / 2, y = r.y + r.height / 2; return [x, y, document.elementFromPoint(x, y) === e]; }
  const L = e.getTotalLength(), m = e.getScreenCTM();
  for (const f of [0.5, 0.4, 0.6, 0.3, 0.7, 0.2, 0.8, 0.1, 0.9]) {
    const q = e.getPointAtLength(f * L), p = new DOMPoint(q.x, q.y).matrixTransform(m);
    if (document.elementFromPoint(p.x, p.y) === e) return [p.x, p.y, true];
  }
  return [0, 0, false];
})"""
TIP = """(() => { const t = document.getElementById("tip");
  return {hidden: t.hidden, for: t.dataset.for, head: (t.querySelector(".head") || {}).textContent,
          rows: Object.fromEntries([...t.querySelectorAll("tr[data-key]")].map(r => [r.dataset.key, [...r.children].map(c => c.textContent)]))}; })()"""


def _run(*argv: str) -> tuple[int, str]:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(list(argv))
    return code, out.getvalue()


@pytest.fixture(scope="module")
def browser():
    exe = find_chromium()
    if exe is None:
        msg = "chromium not found: apt-get install -y --no-install-recommends chromium (the HTML view tests need it)"
        if os.environ.get("CI", "").strip().lower() in ("true", "1", "yes"):  # no skip under CI (tests/conftest.py)
            pytest.fail(msg)
        pytest.skip(msg)
    b = Browser(exe)
    yield b
    b.close()


def _load(browser, path):
    page = browser.open(path)
    page.js("1")  # collect the events of the load
    return page


def _hover(page, element_id):
    x, y, hit = page.js(f"{POINT}({json.dumps(element_id)})")
    assert hit, f"{element_id}: other elements cover it"
    page.move_mouse(x, y)
    tip = page.js(TIP)
    assert not tip["hidden"] and tip["for"] == element_id, tip
    return tip


def _value(cell: str) -> float:
    return float(cell.split()[0])


def _shown(cell: str, value: float, decimals: int) -> None:
    """The text shows ``value`` rounded to ``decimals`` places."""
    assert _value(cell) == pytest.approx(value, abs=0.5 * 10**-decimals + 1e-9), (cell, value)


def _sig4(cell: str, value: float) -> None:
    """The text shows ``value`` to 4 significant digits."""
    assert _value(cell) == pytest.approx(value, rel=5e-4, abs=1e-12), (cell, value)


def _no_network_no_errors(page, path):
    assert page.console == [], page.console
    assert page.requests == [Path(path).resolve().as_uri()], page.requests  # its own file only
    text = Path(path).read_text(encoding="utf-8")
    assert "default-src 'none'" in text  # the browser refuses any other request
    assert not re.search(r"""(?:src|href)\s*=|<link|@import|url\(""", text)


# ---------------------------------------------------------------------------------------


ARCS_MAP = """name = "arcs"
description = "8 m x 6 m of vinyl, one box, no turning in place: the routes turn on arcs, each motor at its own power"
vehicle = "pioneer3at"
bounds_m = [0.0, 0.0, 8.0, 6.0]
robot_radius_m = 0.3
default_terrain = "vinyl"
radii_m = [0.9, 1.8, 3.0]
turn_in_place = false
start = { x = 1.0, y = 1.0, heading_deg = 0.0 }
goal  = { x = 7.0, y = 5.0, heading_deg = 90.0 }

[[obstacles]]
label = "box"
rect = [3.5, 1.5, 4.5, 3.5]
"""


@pytest.fixture(scope="module")
def plan_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("plan_html")
    (d / "arcs.toml").write_text(ARCS_MAP)
    path = d / "plan.html"
    code, out = _run("plan", str(d / "arcs.toml"), "--compare", "--planner", "lattice", "--json", "--html", str(path))
    assert code == 0
    return json.loads(out), path


def test_plan_view_shows_each_segment_as_the_json_gives_it(browser, plan_run):
    rep, path = plan_run
    assert rep["html"] == str(path) and path.is_file()
    page = _load(browser, path)
    _no_network_no_errors(page, path)
    routes = [rep["routes"]["energy"], rep["routes"]["time"]]
    for k, route in enumerate(routes):
        segs = route["segments"]
        assert page.js(f"document.getElementById('route-{k}').dataset.objective") == route["objective"]
        assert page.js(f"document.querySelectorAll('#route-{k} .seg').length") == len(segs) > 1
        # the drawn geometry is the route's: each driven segment starts at its start and ends
        # where the next one starts (SVG user units are map metres)
        ends = page.js(f"""[...Array({len(segs)}).keys()].map(i => {{ const e = document.getElementById('seg-{k}-' + i);
            const a = e.getPointAtLength(0), b = e.getPointAtLength(e.getTotalLength()); return [a.x, a.y, b.x, b.y]; }})""")
        for i, (s, (ax, ay, bx, by)) in enumerate(zip(segs, ends)):
            if s["kind"] == "turn-in-place":
                continue
            assert (ax, ay) == pytest.approx((s["start"]["x"], s["start"]["y"]), abs=1e-3)
            if i + 1 < len(segs):
                assert (bx, by) == pytest.approx((segs[i + 1]["start"]["x"], segs[i + 1]["start"]["y"]), abs=2e-3)
        for i, s in enumerate(segs):
            tip = _hover(page, f"seg-{k}-{i}")
            assert tip["head"].startswith(f"{route['objective']}-optimal route, segment {i + 1} of {len(segs)} ({s['kind']})")
            r = tip["rows"]
            _shown(r["speed_mps"][1], s["speed_mps"], 3)
            _shown(r["peak_power_left_w"][1], s["peak_power_w"]["left"], 2)
            _shown(r["peak_power_right_w"][1], s["peak_power_w"]["right"], 2)
            _shown(r["energy_j"][1], s["energy_j"], 2)
            _shown(r["time_s"][1], s["time_s"], 2)
            assert r["terrain"][1] == s["terrain"]
    # the test can tell the motors apart: on an arc each draws its own power; the routes differ
    assert any(abs(s["peak_power_w"]["left"] - s["peak_power_w"]["right"]) > 1 for s in routes[1]["segments"] if s["kind"] == "arc")
    assert routes[0]["energy_j"] < routes[1]["energy_j"] - 1
    page.move_mouse(2, 2)  # off every segment: the tooltip goes
    assert page.js(TIP)["hidden"]
    page.js("document.getElementById('seg-1-0').focus()")  # the keyboard reaches a segment too
    assert page.js(TIP)["for"] == "seg-1-0"
    assert page.console == []
    page.close()


def test_turns_in_place_back_to_back_are_each_shown(browser, tmp_path):
    """A turn in place is an arc about its spot; two at one spot are on two rings, each hovered."""
    from types import SimpleNamespace

    from skidsteer.figures.html_view import plan_view, write_view
    from skidsteer.planner.world.maps import load_map
    from skidsteer.planner.routes.route import Segment

    def turn(x, y, h, a, e):
        return Segment((x, y, h), 0.0, 0.0, 0.0, 0.0, "vinyl", 0.0, e, abs(a), {"left": -e, "right": e + 1.25}, "turn-in-place", a, math.copysign(1.0, a))

    segs = (turn(1, 1, 0, math.pi / 2, 30.0), Segment((1, 1, math.pi / 2), 2.0, math.inf, math.inf, 0.8, "vinyl", 0.0, 20.0, 2.5, {"left": 9.0, "right": 9.5}),
            turn(1, 3, math.pi / 2, -math.pi / 4, 12.0), turn(1, 3, math.pi / 4, math.pi / 4, 7.5))  # back over the same angles
    rep = {"objective": "energy", "segments": [s.to_dict() for s in segs], "limit_w": 50.0, "length_m": 2.0, "time_s": 7.0, "energy_j": 69.5}
    res = SimpleNamespace(ok=True, segments=segs, start=(1.0, 1.0, 0.0), goal=(1.0, 3.0, math.pi / 2))
    path = tmp_path / "turns.html"
    title = "turns </script><script>document.title='x'</script> <!-- &amp;"  # text, never markup
    write_view(path, plan_view(load_map("lab"), [res], [rep], title=title))
    assert path.read_text().count("</script>") == 2  # the data's and the code's own end tags only
    page = _load(browser, path)
    _no_network_no_errors(page, path)
    assert page.js("document.querySelector('h1').textContent") == page.js("document.title") == title
    assert page.js("document.querySelectorAll('.seg').length") == 4
    for i, s in enumerate(rep["segments"]):
        r = _hover(page, f"seg-0-{i}")["rows"]
        _shown(r["energy_j"][1], s["energy_j"], 2)
        _shown(r["peak_power_left_w"][1], s["peak_power_w"]["left"], 2)
        _shown(r["peak_power_right_w"][1], s["peak_power_w"]["right"], 2)
        if s["kind"] == "turn-in-place":
            _shown(r["angle_deg"][1], math.degrees(s["angle_rad"]), 1)
            _shown(r["yaw_rate_rps"][1], s["yaw_rate_rps"], 3)
    page.close()


# ---------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def compare_runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("compare_html")
    runs = {}
    # 1 s windows; and one window longer than the 4 s log, which holds every scored sample
    for name, window in (("short", "1"), ("whole", "4.1")):
        code, out = _run("compare", str(BAD / "clean.csv"), str(BAD / "nan_runs.csv"), "--no-rollout", "--window", window,
                         "--json", "--html", str(d / f"{name}.html"))
        assert code == 0
        runs[name] = (json.loads(out), d / f"{name}.html")
    return runs


def test_compare_view_shows_each_window_as_the_json_gives_it(browser, compare_runs):
    rep, path = compare_runs["short"]
    assert rep["html"] == str(path)
    page = _load(browser, path)
    _no_network_no_errors(page, path)
    for k, log in enumerate(rep["logs"]):
        w = log["windows"]
        assert page.js(f"document.querySelectorAll('#log-{k} .win').length") == w["count"] == len(w["start_s"]) >= 3
        for i, (t0, err) in enumerate(zip(w["start_s"], w["charge_error_pct"])):
            tip = _hover(page, f"cwin-{k}-{i}")
            m = re.search(r"t = (\S+) to (\S+) s; charge error (\S+) %", tip["head"])
            assert m, tip["head"]
            _shown(m.group(1), t0, 2)
            _shown(m.group(2), t0 + w["window_s"], 2)
            _shown(m.group(3), err, 2)
            assert set(tip["rows"]) == set(log["channels"])  # every compared channel, each in its unit
            assert all(f"[{c['unit']}]" in tip["rows"][n][0] for n, c in log["channels"].items())
    page.close()


def test_a_window_over_the_whole_log_shows_the_channel_metrics_of_the_json(browser, compare_runs):
    """One window holding every scored sample: its residual rms and bias per channel are the
    report's RMSE and bias of the whole log, computed by compare's own metrics."""
    rep, path = compare_runs["whole"]
    page = _load(browser, path)
    _no_network_no_errors(page, path)
    for k, log in enumerate(rep["logs"]):
        assert log["windows"]["count"] == 1
        rows = _hover(page, f"cwin-{k}-0")["rows"]
        for name, ch in log["channels"].items():
            cells = rows[name]  # channel, measured mean, predicted mean, rms, bias, samples
            _sig4(cells[3], ch["rmse"])
            _sig4(cells[4], ch["bias"])
            assert int(cells[5]) == ch["n"]
            # the bias is the difference of the means shown
            assert _value(cells[2]) - _value(cells[1]) == pytest.approx(ch["bias"], abs=2e-3 * max(1.0, abs(_value(cells[1]))))
    page.close()


# ---------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def diagnose_run(tmp_path_factory, simulated_log):
    """Viscous friction in the plant, only side-asymmetry offered: the failure stays unexplained."""
    log = simulated_log("viscous")[0]
    path = tmp_path_factory.mktemp("diagnose_html") / "diagnose.html"
    code, out = _run("diagnose", str(log), "--candidates", "side-asymmetry", "--max-effects", "1", "--json", "--html", str(path))
    assert code == 0
    return json.loads(out), path


def test_diagnose_view_marks_the_windows_where_it_fails(browser, diagnose_run):
    rep, path = diagnose_run
    assert rep["status"] == "unexplained" and rep["html"] == str(path)
    flagged = rep["unexplained"]["windows"]
    assert flagged
    page = _load(browser, path)
    _no_network_no_errors(page, path)
    n = page.js("document.querySelectorAll('#log-0 .win').length")
    assert page.js("document.querySelectorAll('#log-0 .flag').length") == len(flagged)
    wins = []
    for i in range(n):
        tip = _hover(page, f"dwin-0-{i}")
        m = re.search(r"t = (\S+) to (\S+) s, (\d+) samples", tip["head"])
        assert set(tip["rows"]) == {"i_l", "i_r", "u_l", "u_r", "all"}
        wins.append((float(m.group(1)), float(m.group(2)), int(m.group(3)), _value(tip["rows"]["all"][-1])))
    # the windows tile the log's used samples, 10 s each
    assert sum(w[2] for w in wins) == rep["samples"][0]["used"]
    assert all(b[0] > a[1] and b[0] - a[0] == pytest.approx(10.0, abs=0.05) for a, b in zip(wins, wins[1:]))
    # the report's worst 10 s windows are among them, with the rms the report gives
    for i, f in enumerate(flagged):
        tip = _hover(page, f"flag-0-{i}")
        assert f["kind"] in tip["head"]
        _shown(tip["rows"]["rms"][1], f["rms"], 2)
        if f["kind"] == "worst 10 s":
            same = [w for w in wins if abs(w[0] - f["start_s"]) < 0.005]
            assert len(same) == 1, (f, wins)
            assert same[0][1] == pytest.approx(f["end_s"], abs=0.005)
            assert same[0][3] == pytest.approx(f["rms"], abs=0.005 + 1e-9)
    page.close()


def test_html_outside_a_folder_or_over_an_out_plot_is_refused_before_the_work(tmp_path, capsys):
    clean = str(BAD / "clean.csv")
    assert main(["compare", clean, "--html", str(tmp_path / "missing" / "v.html")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["compare", clean, "--out", str(tmp_path), "--html", str(tmp_path / "residuals.png")]) == 2
    assert "also writes into --out" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
