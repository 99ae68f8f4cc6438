"""The interactive views (``--html`` of `plan`, `compare` and `diagnose`): one self-contained
HTML file each, opened without a network.

The SVG is built here (pure Python string building, one element per route segment or residual
window); the values a tooltip shows are embedded as JSON (``<script type="application/json">``)
and a short inline script formats them on hover or keyboard focus. Nothing is fetched: no
CDN, no font, no image file, and a Content-Security-Policy of ``default-src 'none'`` makes the
browser refuse any request the page might try.

The numbers are those of the command's JSON report (a plan's segments, a comparison's charge
windows, a diagnosis's flagged windows) plus per-window residual statistics computed from the
same predictions (``comparison_windows``, ``diagnosis_windows``).
"""

from __future__ import annotations

import html as _html
import json
import math
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from skidsteer.model.reporting import jsonable

__all__ = ["comparison_view", "comparison_windows", "diagnosis_view", "diagnosis_windows", "plan_view", "write_view"]

#: units of the channels a residual panel shows
UNITS = {"i_l": "A", "i_r": "A", "u_l": "V", "u_r": "V", "P_l": "W", "P_r": "W", "omega_l": "rad/s", "omega_r": "rad/s"}
#: inferno-like colour stops for a segment's peak motor power over the limit (0 .. 1)
_STOPS = ((0.0, (0, 0, 4)), (0.25, (87, 16, 110)), (0.5, (188, 55, 84)), (0.75, (249, 142, 9)), (1.0, (252, 255, 164)))
_TERRAIN_FILL = ("#e5f5e0", "#fdd0a2", "#dadaeb", "#fee6ce", "#c6dbef", "#f2f0f7", "#fcbba1", "#d9d9d9")
PANEL_W = 900  # residual panels: plot width [px]
PANEL_H = 110  # and height per channel [px]
_LEFT, _RIGHT, _TOP, _BOTTOM = 70, 12, 8, 34

_CSS = """
body { font: 14px/1.4 system-ui, sans-serif; margin: 16px; color: #222; }
h1 { font-size: 18px; margin: 0 0 6px; } h2 { font-size: 15px; margin: 18px 0 4px; }
.note { color: #555; font-size: 12px; margin: 2px 0; }
.views { display: flex; flex-wrap: wrap; gap: 16px; }
svg { background: #fff; border: 1px solid #ccc; }
.seg { fill: none; stroke-linecap: butt; stroke-linejoin: round; stroke-width: 5px; cursor: crosshair; }
.seg:hover, .seg:focus, .seg.on { stroke: #00bcd4 !important; stroke-width: 8px; outline: none; }
.win { fill: #1f77b4; fill-opacity: 0.0; stroke: #1f77b4; stroke-opacity: 0.25; cursor: crosshair; }
.win:hover, .win:focus, .win.on { fill-opacity: 0.18; outline: none; }
.flag { fill: #ff7f0e; fill-opacity: 0.12; stroke: #ff7f0e; cursor: crosshair; }
.flag:hover, .flag:focus, .flag.on { fill-opacity: 0.35; outline: none; }
.bg { pointer-events: none; }
#tip { position: fixed; z-index: 10; background: #fffff4; border: 1px solid #888; padding: 6px 8px; font-size: 12px;
       box-shadow: 2px 2px 6px rgba(0,0,0,.25); pointer-events: none; max-width: 720px; }
#tip table { border-collapse: collapse; } #tip th, #tip td { padding: 1px 6px; text-align: right; white-space: nowrap; }
#tip th:first-child, #tip td:first-child { text-align: left; } #tip .head { font-weight: bold; margin-bottom: 3px; }
"""

_JS = r"""
(function () {
  "use strict";
  const DATA = JSON.parse(document.getElementById("view-data").textContent);
  const tip = document.getElementById("tip");
  function num(v, d) { return (typeof v === "number" && isFinite(v)) ? v.toFixed(d) : (v === null || v === undefined ? "n/a" : String(v)); }
  function sig(v) { return (typeof v === "number" && isFinite(v)) ? Number(v.toPrecision(4)).toString() : "n/a"; }
  function el(tag, text, attrs) {
    const e = document.createElement(tag);
    if (text !== undefined && text !== null) e.textContent = text;
    for (const k in (attrs || {})) e.setAttribute(k, attrs[k]);
    return e;
  }
  function table(head, rows) {  // rows: [key, label, cells...]; each row carries data-key
    const t = el("table");
    const hr = el("tr"); head.forEach(h => hr.appendChild(el("th", h))); t.appendChild(hr);
    rows.forEach(r => {
      const tr = el("tr", null, {"data-key": r[0]});
      r.slice(1).forEach((c, i) => tr.appendChild(el(i ? "td" : "th", c)));
      t.appendChild(tr);
    });
    return t;
  }
  const RENDER = {
    seg: function (e) {
      const r = DATA.routes[+e.dataset.route], s = r.segments[+e.dataset.index];
      const turn = s.kind === "turn-in-place";
      const rows = [["speed_mps", "speed", num(s.speed_mps, 3) + " m/s"]];
      if (turn) rows.push(["yaw_rate_rps", "yaw rate", num(s.yaw_rate_rps, 3) + " rad/s"], ["angle_deg", "turn", num(s.angle_rad * 180 / Math.PI, 1) + " deg"]);
      rows.push(["peak_power_left_w", "peak power, left motor", num(s.peak_power_w.left, 2) + " W"],
                ["peak_power_right_w", "peak power, right motor", num(s.peak_power_w.right, 2) + " W"],
                ["energy_j", "energy", num(s.energy_j, 2) + " J"],
                ["time_s", "time", num(s.time_s, 2) + " s"],
                ["length_m", "length", num(s.length_m, 2) + " m"],
                ["terrain", "terrain", String(s.terrain)]);
      return [r.objective + "-optimal route, segment " + (+e.dataset.index + 1) + " of " + r.segments.length + " (" + s.kind + ")",
              table(["", "value"], rows)];
    },
    cwin: function (e) {
      const L = DATA.logs[+e.dataset.log], w = L.windows[+e.dataset.index];
      const rows = L.channels.map(c => { const s = w.channels[c]; return [c, c + " [" + s.unit + "]", sig(s.measured_mean), sig(s.predicted_mean), sig(s.rms), sig(s.bias), String(s.n)]; });
      return ["window " + (+e.dataset.index + 1) + " of " + L.windows.length + ": t = " + num(w.start_s, 2) + " to " + num(w.end_s, 2) + " s; charge error " + num(w.charge_error_pct, 2) + " %",
              table(["channel", "measured mean", "predicted mean", "residual rms", "bias", "samples"], rows)];
    },
    dwin: function (e) {
      const L = DATA.logs[+e.dataset.log], w = L.windows[+e.dataset.index];
      const rows = L.channels.map(c => { const s = w.channels[c]; return [c, c + " [" + s.unit + "]", sig(s.rms_baseline), sig(s.rms_final), num(s.baseline_over_noise, 2), num(s.final_over_noise, 2)]; });
      rows.push(["all", "all channels", "", "", "", num(w.final_over_noise, 2)]);
      return ["window " + (+e.dataset.index + 1) + " of " + L.windows.length + ": t = " + num(w.start_s, 2) + " to " + num(w.end_s, 2) + " s, " + w.n + " samples",
              table(["channel", "baseline rms", "final rms", "baseline / noise", "final / noise"], rows)];
    },
    flag: function (e) {
      const f = DATA.logs[+e.dataset.log].flagged[+e.dataset.index];
      return ["unexplained (" + f.kind + "): t = " + num(f.start_s, 2) + " to " + num(f.end_s, 2) + " s",
              table(["", "value"], [["rms", "rms of the scaled residual", num(f.rms, 2) + " x noise"]])];
    }
  };
  let current = null;
  function place(x, y) {
    const w = tip.offsetWidth, h = tip.offsetHeight;
    tip.style.left = Math.max(0, Math.min(x + 14, window.innerWidth - w - 4)) + "px";
    tip.style.top = Math.max(0, Math.min(y + 14, window.innerHeight - h - 4)) + "px";
  }
  function show(target, x, y) {
    if (current) current.classList.remove("on");
    current = target; target.classList.add("on");
    const parts = RENDER[target.dataset.tip](target);
    tip.replaceChildren(el("div", parts[0], {"class": "head"}), parts[1]);
    tip.hidden = false; tip.dataset.for = target.id;
    place(x, y);
  }
  function hide() { if (current) current.classList.remove("on"); current = null; tip.hidden = true; tip.dataset.for = ""; }
  document.addEventListener("mouseover", ev => {
    const t = ev.target.closest ? ev.target.closest("[data-tip]") : null;
    if (t) show(t, ev.clientX, ev.clientY); else hide();
  });
  document.addEventListener("mousemove", ev => { if (current) place(ev.clientX, ev.clientY); });
  document.addEventListener("focusin", ev => {
    const t = ev.target.closest ? ev.target.closest("[data-tip]") : null;
    if (t) { const b = t.getBoundingClientRect(); show(t, b.right, b.top); }
  });
  document.addEventListener("keydown", ev => { if (ev.key === "Escape") hide(); });
})();
"""


def _page(title: str, notes: Sequence[str], body: str, data: Mapping[str, Any]) -> str:
    """The whole document: CSS, body, the data as JSON and the script, all inline."""
    # "<" escaped inside the JSON: no "</script>" or "<!--" can end the data block early
    blob = json.dumps(jsonable(data), allow_nan=False, separators=(",", ":")).replace("<", "\\u003c")
    e = _html.escape
    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'\">\n"
        f"<title>{e(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n<h1>{e(title)}</h1>\n"
        + "".join(f"<p class=\"note\">{e(n)}</p>\n" for n in notes)
        + body
        + "\n<div id=\"tip\" role=\"tooltip\" hidden></div>\n"
        f"<script type=\"application/json\" id=\"view-data\">{blob}</script>\n<script>{_JS}</script>\n</body>\n</html>\n"
    )


def write_view(path: str | Path, page: str) -> str:
    """Write an HTML view whole or not at all (temporary file beside ``path``, then rename).

    Parameters
    ----------
    path : str or Path
        The ``.html`` file.
    page : str
        The document (``plan_view``, ``comparison_view``, ``diagnosis_view``).

    Returns
    -------
    str
        The path written.
    """
    from skidsteer.model.fileio import write_text_atomic

    return write_text_atomic(path, page)


# ---------------------------------------------------------------------------------------
# plan


def _colour(frac: float) -> str:
    f = min(max(frac if math.isfinite(frac) else 1.0, 0.0), 1.0)
    for (a, ca), (b, cb) in zip(_STOPS[:-1], _STOPS[1:]):
        if f <= b:
            u = (f - a) / (b - a)
            return "#%02x%02x%02x" % tuple(round(x + u * (y - x)) for x, y in zip(ca, cb))
    return "#%02x%02x%02x" % _STOPS[-1][1]


def _segment_points(seg: Any, turn_r_m: float) -> list[tuple[float, float]]:
    """Points along a segment [m]; a turn in place is drawn as an arc of radius ``turn_r_m``
    about its spot, from the start heading through the heading change."""
    from skidsteer.planner.search.dubins import propagate
    from skidsteer.planner.routes.route import is_reversed

    x, y, h = seg.start
    if seg.kind == "turn-in-place":
        a = max(abs(seg.angle_rad), 0.15) * (1.0 if seg.angle_rad >= 0 else -1.0)  # a tiny turn still has a visible mark
        a = max(min(a, 2 * math.pi - 0.05), -(2 * math.pi - 0.05))
        n = max(3, int(abs(a) / 0.1) + 1)
        return [(x + turn_r_m * math.cos(h + a * k / (n - 1)), y + turn_r_m * math.sin(h + a * k / (n - 1))) for k in range(n)]
    rev = is_reversed(seg)
    kap = 0.0 if not math.isfinite(seg.radius_m) else 1.0 / seg.radius_m
    n = 2 if kap == 0.0 else max(3, int(abs(kap * seg.length_m) / 0.05) + 2)
    p0 = (x, y, h + (math.pi if rev else 0.0))
    return [propagate(p0, kap, seg.length_m * k / (n - 1))[:2] for k in range(n)]


def _path_d(pts: Sequence[tuple[float, float]]) -> str:
    return "M" + " L".join(f"{x:.4f} {y:.4f}" for x, y in pts)


def _map_background(tmap: Any, nx: int = 120) -> str:
    """Terrains (cells, run-length merged), obstacles and no-go zones, in map metres."""
    x0, y0, x1, y1 = tmap.bounds
    ny = max(2, int(round(nx * (y1 - y0) / max(x1 - x0, 1e-9))))
    dx, dy = (x1 - x0) / nx, (y1 - y0) / ny
    X, Y = np.meshgrid(x0 + dx * (np.arange(nx) + 0.5), y0 + dy * (np.arange(ny) + 0.5))
    out = ['<g class="bg" shape-rendering="crispEdges">']

    def runs(grid: np.ndarray, style: Any) -> None:
        for j in range(ny):
            row, i = grid[j], 0
            while i < nx:
                k = i
                while k + 1 < nx and row[k + 1] == row[i]:
                    k += 1
                s = style(row[i])
                if s:
                    out.append(f'<rect x="{x0 + i * dx:.4f}" y="{y0 + j * dy:.4f}" width="{(k - i + 1) * dx:.4f}" height="{dy:.4f}" {s}/>')
                i = k + 1

    runs(np.asarray(tmap.terrain_index(X, Y), int), lambda v: f'fill="{_TERRAIN_FILL[int(v) % len(_TERRAIN_FILL)]}"')
    for shapes, fill, op in ((tmap.obstacles, "#555", 1.0), (tmap.nogo, "#1f77b4", 0.45)):
        for s in shapes:
            o = np.asarray(s.outline())
            if len(o) == 0 and hasattr(s, "contains"):  # a raster (map_server walls, unknown cells)
                runs(np.asarray(s.contains(X, Y), bool), lambda v, f=fill, a=op: f'fill="{f}" fill-opacity="{a}"' if v else "")
            elif len(o):
                out.append(f'<path d="{_path_d([tuple(p) for p in o])} Z" fill="{fill}" fill-opacity="{op}"/>')
    out.append("</g>")
    return "".join(out)


def _route_panel(tmap: Any, result: Any, k: int, rep: Mapping[str, Any], bg: str, width_px: int = 560) -> str:
    x0, y0, x1, y1 = tmap.bounds
    w, h = x1 - x0, y1 - y0
    turn_r = 0.025 * math.hypot(w, h)
    limit = float(rep.get("limit_w") or math.nan)
    segs, ring, spot = [], 0, None
    for i, (seg, sd) in enumerate(zip(result.segments, rep["segments"])):
        pk = sd["peak_power_w"]
        frac = max(pk["left"], pk["right"]) / limit if math.isfinite(limit) and limit > 0 else 0.5
        if seg.kind == "turn-in-place":  # back-to-back turns at one spot: each on its own ring, each can be hovered
            here = (round(seg.start[0], 3), round(seg.start[1], 3))
            ring, spot = (ring + 1 if here == spot else 0), here
        else:
            spot = None
        pts = _segment_points(seg, turn_r * (1.0 + 0.4 * ring))
        drawn = sum(math.dist(a, b) for a, b in zip(pts, pts[1:]))
        segs.append((drawn, f'<path id="seg-{k}-{i}" class="seg" data-tip="seg" data-route="{k}" data-index="{i}" tabindex="0" '
                    f'vector-effect="non-scaling-stroke" stroke="{_colour(frac)}" d="{_path_d(pts)}"/>'))
    # the shortest on top: a segment a few pixels long is not hidden under its neighbours
    segs = [svg for _, svg in sorted(segs, key=lambda p: -p[0])]
    (sx, sy, _), (gx, gy, _) = result.start, result.goal
    mark = (f'<circle cx="{sx}" cy="{sy}" r="{turn_r * 0.5:.4f}" fill="#2ca02c" class="bg"/>'
            f'<circle cx="{gx}" cy="{gy}" r="{turn_r * 0.5:.4f}" fill="#d62728" class="bg"/>')
    hpx = int(round(width_px * h / w))
    head = (f"{rep['objective']}-optimal route: {rep['length_m']:.2f} m, {rep['time_s']:.2f} s, {rep['energy_j']:.1f} J, "
            f"{len(rep['segments'])} segments")
    return (f'<figure><figcaption>{_html.escape(head)}</figcaption>'
            f'<svg class="map" id="route-{k}" data-objective="{_html.escape(rep["objective"])}" width="{width_px}" height="{hpx}" '
            f'viewBox="{x0} {-y1} {w} {h}" xmlns="http://www.w3.org/2000/svg">'
            f'<g transform="scale(1,-1)">{bg}{mark}<g class="segments">{"".join(segs)}</g></g></svg></figure>')


def plan_view(tmap: Any, results: Sequence[Any], reports: Sequence[Mapping[str, Any]], title: str | None = None) -> str:
    """The HTML view of `plan`: each route found on its map, one SVG path per segment; hovering
    (or focusing) a segment shows its speed, each motor's peak power, energy, time, length and
    terrain, as the JSON report gives them.

    Parameters
    ----------
    tmap : TerrainMap
        The map planned on.
    results : sequence of PlanResult
        The plans (those without a route are left out).
    reports : sequence of dict
        Their JSON reports (``RoutePlans.route_reports``), in the same order.
    title : str, optional
        The page's title (default: the map's name).

    Returns
    -------
    str
        The document.
    """
    pairs = [(r, rep) for r, rep in zip(results, reports) if r.ok]
    bg = _map_background(tmap)
    body = '<div class="views">' + "".join(_route_panel(tmap, r, k, rep, bg) for k, (r, rep) in enumerate(pairs)) + "</div>"
    x0, y0, x1, y1 = tmap.bounds
    swatches = " ".join(f'<span style="background:{_TERRAIN_FILL[i % len(_TERRAIN_FILL)]};border:1px solid #aaa">&nbsp;&nbsp;&nbsp;</span> {_html.escape(n)}'
                        for i, n in enumerate(tmap.terrain_names()))
    body = f'<p class="note">terrains: {swatches}</p>' + body
    notes = [f"map {tmap.name}: x {x0:g} to {x1:g} m (left to right), y {y0:g} to {y1:g} m (bottom to top); start green, goal red; "
             "dark grey obstacles, blue no-go zones.",
             "Segment colour: its larger peak motor power over the limit (black 0, yellow at the limit); a turn in place is the small arc "
             "about its spot. Hover or tab to a segment for its values (the exact model's, as in --json)."]
    data = {"kind": "plan", "map": tmap.name, "routes": [{"objective": rep["objective"], "segments": rep["segments"], "limit_w": rep.get("limit_w"),
                                                           "energy_j": rep["energy_j"], "time_s": rep["time_s"]} for _, rep in pairs]}
    return _page(title or f"skidsteer plan: {tmap.name}", notes, body, data)


# ---------------------------------------------------------------------------------------
# residual panels (compare, diagnose)


def _ticks(lo: float, hi: float, n: int = 5) -> list[float]:
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
        return [lo] if math.isfinite(lo) else []
    raw = (hi - lo) / n
    mag = 10 ** math.floor(math.log10(raw))
    step = next(m * mag for m in (1, 2, 5, 10) if m * mag >= raw)
    return [v for v in np.arange(math.ceil(lo / step) * step, hi + 1e-9 * step, step)]


def _series_path(t: np.ndarray, y: np.ndarray, X: Any, Y: Any) -> str:
    """A polyline of ``y(t)`` in pixels, min and max per pixel column when there are more
    samples than columns (spikes stay visible); broken where samples are missing."""
    ok = np.isfinite(y)
    if not ok.any():
        return ""
    cols = np.floor(X(t)).astype(int)
    parts: list[str] = []
    pen = "M"
    if ok.sum() <= 2 * PANEL_W:
        for tx, yv, good in zip(X(t), y, ok):
            if not good:
                pen = "M"
                continue
            parts.append(f"{pen}{tx:.1f} {Y(yv):.1f}")
            pen = "L"
        return " ".join(parts)
    starts = np.r_[0, np.flatnonzero(np.diff(cols)) + 1]  # the samples of each pixel column (times ascending)
    with np.errstate(invalid="ignore"):
        lo, hi = np.fmin.reduceat(y, starts), np.fmax.reduceat(y, starts)  # NaN only where a column has no sample
    for c, a, b in zip(cols[starts], lo, hi):
        if not (math.isfinite(a) and math.isfinite(b)):
            pen = "M"
            continue
        parts.append(f"{pen}{c + 0.5:.1f} {Y(a):.1f} L{c + 0.5:.1f} {Y(b):.1f}")
        pen = "L"
    return " ".join(parts)


def _residual_svg(k: int, t: np.ndarray, series: Mapping[str, Sequence[tuple[np.ndarray, str, str]]], windows: Sequence[Mapping[str, Any]],
                  win_kind: str, flagged: Sequence[Mapping[str, Any]] = ()) -> str:
    """Stacked panels (one per channel) of residual series over time, with one transparent
    rectangle per window spanning every panel (``data-tip`` ``win_kind``) and the flagged
    windows (``flag``) drawn over them."""
    chans = list(series)
    top0 = _TOP + (14 if flagged else 0)  # a strip above the panels for the flagged windows
    t0, t1 = float(t[0]), float(t[-1]) if float(t[-1]) > float(t[0]) else float(t[0]) + 1.0
    W = PANEL_W
    H = top0 + PANEL_H * len(chans) + _BOTTOM

    def X(v: Any) -> Any:
        return _LEFT + (np.asarray(v, float) - t0) / (t1 - t0) * W

    out = [f'<svg class="residuals" id="log-{k}" width="{_LEFT + W + _RIGHT}" height="{H}" xmlns="http://www.w3.org/2000/svg" font-size="11">']
    for j, c in enumerate(chans):
        top = top0 + PANEL_H * j
        ys = np.concatenate([np.asarray(y, float)[np.isfinite(y)] for y, _, _ in series[c]] + [np.zeros(1)])
        lo, hi = float(np.min(ys)), float(np.max(ys))
        pad = 0.05 * (hi - lo) if hi > lo else 1.0
        lo, hi = lo - pad, hi + pad

        def Y(v: Any, top: float = top, lo: float = lo, hi: float = hi) -> Any:
            return top + 4 + (hi - np.asarray(v, float)) / (hi - lo) * (PANEL_H - 8)

        out.append(f'<g class="bg"><rect x="{_LEFT}" y="{top}" width="{W}" height="{PANEL_H}" fill="none" stroke="#999"/>'
                   f'<line x1="{_LEFT}" x2="{_LEFT + W}" y1="{Y(0.0):.1f}" y2="{Y(0.0):.1f}" stroke="#000" stroke-width="0.5"/>')
        for v in _ticks(lo, hi, 3):
            out.append(f'<text x="{_LEFT - 4}" y="{Y(v) + 4:.1f}" text-anchor="end">{v:g}</text>')
        unit = UNITS.get(c, "")
        out.append(f'<text x="12" y="{top + PANEL_H / 2:.1f}" transform="rotate(-90 12 {top + PANEL_H / 2:.1f})" text-anchor="middle">'
                   f'{_html.escape(c)} residual [{unit}]</text>')
        for y, colour, label in series[c]:
            out.append(f'<path d="{_series_path(t, np.asarray(y, float), X, Y)}" fill="none" stroke="{colour}" stroke-width="1"><title>{_html.escape(label)}</title></path>')
        out.append("</g>")
    base = top0 + PANEL_H * len(chans)
    out.append('<g class="bg">')
    for v in _ticks(t0, t1, 8):
        out.append(f'<text x="{float(X(v)):.1f}" y="{base + 14}" text-anchor="middle">{v:g}</text>')
    out.append(f'<text x="{_LEFT + W / 2}" y="{base + 29}" text-anchor="middle">t [s]</text></g>')
    for i, w in enumerate(windows):
        a, b = float(X(max(w["start_s"], t0))), float(X(min(w["end_s"], t1)))
        out.append(f'<rect id="{win_kind}-{k}-{i}" class="win" data-tip="{win_kind}" data-log="{k}" data-index="{i}" tabindex="0" '
                   f'x="{a:.2f}" y="{top0}" width="{max(b - a, 1.0):.2f}" height="{PANEL_H * len(chans)}"/>')
    for i, w in enumerate(flagged):
        a, b = float(X(max(w["start_s"], t0))), float(X(min(w["end_s"], t1)))
        out.append(f'<rect id="flag-{k}-{i}" class="flag" data-tip="flag" data-log="{k}" data-index="{i}" tabindex="0" '
                   f'x="{a:.2f}" y="{_TOP - 4}" width="{max(b - a, 1.0):.2f}" height="14"/>')
    out.append("</svg>")
    return "".join(out)


def _stats(r: np.ndarray) -> tuple[float, float, int]:
    """(rms, mean, n) of the finite values of ``r``."""
    r = r[np.isfinite(r)]
    if r.size == 0:
        return math.nan, math.nan, 0
    return float(np.sqrt(np.mean(r**2))), float(np.mean(r)), int(r.size)


def _comparison_series(c: Any) -> tuple[np.ndarray, dict[str, tuple[np.ndarray, np.ndarray]]]:
    """The log's times and, per compared channel, measured and predicted where both are
    scored (``compare.channel_metrics``' samples: predicted samples, both finite)."""
    from skidsteer.model.measurement.compare_metrics import measured_channels, predicted_for_comparison

    meas = measured_channels(c.log)
    out = {}
    for name in c.channels:
        y = np.where(c.one_step.mask, np.asarray(meas[name], float), np.nan)
        yhat = np.asarray(predicted_for_comparison(c.one_step, c.log, name), float)
        both = np.isfinite(y) & np.isfinite(yhat)
        out[name] = (np.where(both, y, np.nan), np.where(both, yhat, np.nan))
    return np.asarray(c.log.t, float), out


def comparison_windows(c: Any) -> list[dict[str, Any]]:
    """Per charge window of a log comparison (``LogComparison.windows``: its starts, its
    length), each channel's one-step statistics there.

    Parameters
    ----------
    c : LogComparison
        One log's comparison.

    Returns
    -------
    list of dict
        ``start_s``, ``end_s`` [s], ``charge_error_pct`` (the report's) and ``channels``:
        per channel ``measured_mean``, ``predicted_mean``, ``rms`` and ``bias`` of the
        residual (predicted - measured) in the channel's unit, ``n`` samples and ``unit``.
        A window holds the samples with ``start_s <= t < end_s``, as the charge error's.
    """
    t, ch = _comparison_series(c)
    w = c.windows
    out = []
    for a, err in zip(w.get("start_s", []), w.get("charge_error_pct", [])):
        b = a + float(w["window_s"])
        sel = (t >= a) & (t < b)
        chans = {}
        for name, (y, yhat) in ch.items():
            rms, bias, n = _stats(yhat[sel] - y[sel])
            chans[name] = {"measured_mean": _stats(y[sel])[1], "predicted_mean": _stats(yhat[sel])[1], "rms": rms, "bias": bias, "n": n, "unit": UNITS.get(name, "")}
        out.append({"start_s": float(a), "end_s": float(b), "charge_error_pct": err, "channels": chans})
    return out


def comparison_view(results: Sequence[Any], title: str = "skidsteer compare") -> str:
    """The HTML view of `compare`: per log, the one-step residual (predicted - measured) of
    every channel over time, and one rectangle per charge window; hovering (or focusing) a
    window shows its charge error and each channel's measured and predicted mean, residual
    rms, bias and samples.

    Parameters
    ----------
    results : sequence of LogComparison
        One per log.
    title : str
        The page's title.

    Returns
    -------
    str
        The document.
    """
    body, logs = [], []
    for k, c in enumerate(results):
        t, ch = _comparison_series(c)
        wins = comparison_windows(c)
        series = {n: [(yhat - y, "#1f77b4", "one-step residual (predicted - measured)")] for n, (y, yhat) in ch.items()}
        fits = ", ".join(f"{n} {m.fit_pct:.1f} %" for n, m in c.channels.items() if math.isfinite(m.fit_pct))
        body.append(f"<h2>{_html.escape(str(c.log.path))}</h2>"
                    f"<p class=\"note\">{_html.escape(c.vehicle.name)} on {_html.escape(c.terrain.name)}; one-step fit {_html.escape(fits)}; "
                    f"charge error {c.charge_error_pct:+.2f} %; {len(wins)} windows of {float(c.windows.get('window_s', math.nan)):g} s</p>")
        if len(t) >= 2:
            body.append(_residual_svg(k, t, series, wins, "cwin"))
        logs.append({"file": str(c.log.path), "channels": list(ch), "windows": wins})
    notes = ["One-step residuals (predicted - measured) per channel; hover or tab to a window for its charge error and channel statistics "
             "(windows shorter than half their length in predicted samples are not scored, as in --json)."]
    return _page(title, notes, "".join(body), {"kind": "compare", "logs": logs})


def diagnosis_windows(res: Any, window_s: float = 10.0) -> list[list[dict[str, Any]]]:
    """Per log of a diagnosis, consecutive windows of ``window_s`` seconds of its used samples,
    as the report's worst windows (``diagnose_where.windows``): each channel's residual rms there.

    Parameters
    ----------
    res : DiagnoseResult
        The diagnosis (``residual_series``).
    window_s : float
        Window length [s].

    Returns
    -------
    list of list of dict
        Per log, per window holding samples: ``start_s``, ``end_s`` (its first and last
        sample's time [s]), ``n``, ``final_over_noise`` (rms of the final residual scaled by
        its expected noise, all channels: the report's window ``rms``) and ``channels``: per
        channel ``rms_baseline``, ``rms_final`` [A or V], ``baseline_over_noise``,
        ``final_over_noise`` (scaled as the report scales them) and ``unit``.
    """
    s = res.residual_series
    out = []
    for t, before, after, d in zip(s["t"], s["before"], s["after"], s["data"]):
        t = np.asarray(t, float)
        wins = []
        idx = np.floor((t - t[0]) / window_s).astype(int) if t.size else np.zeros(0, int)
        for j in np.unique(idx):
            sel = idx == j
            chans, z2 = {}, []
            for c in d.channels:
                rb, rf, sc = (np.asarray(x, float)[sel] for x in (before[c], after[c], d.scale[c]))
                z2.append((rf / sc) ** 2)
                chans[c] = {"rms_baseline": _stats(rb)[0], "rms_final": _stats(rf)[0], "baseline_over_noise": _stats(rb / sc)[0],
                            "final_over_noise": _stats(rf / sc)[0], "unit": UNITS.get(c, "")}
            z = np.concatenate(z2) if z2 else np.zeros(0)
            wins.append({"start_s": float(t[sel][0]), "end_s": float(t[sel][-1]), "n": int(sel.sum()),
                         "final_over_noise": math.sqrt(float(np.mean(z))) if z.size else math.nan, "channels": chans})
        out.append(wins)
    return out


def diagnosis_view(res: Any, window_s: float = 10.0, title: str = "skidsteer diagnose") -> str:
    """The HTML view of `diagnose`: per log, the residual of every channel before (baseline)
    and after the added effects (final), one rectangle per ``window_s`` window, and the
    report's unexplained windows marked above them; hovering (or focusing) a window shows
    each channel's baseline and final rms, a marked window its rms as reported.

    Parameters
    ----------
    res : DiagnoseResult
        The diagnosis.
    window_s : float
        Window length [s] (default 10, as the report's worst windows).
    title : str
        The page's title.

    Returns
    -------
    str
        The document.
    """
    s = res.residual_series
    flagged_all = (res.unexplained or {}).get("windows", [])
    body, logs = [], []
    for k, (t, before, after, path, wins) in enumerate(zip(s["t"], s["before"], s["after"], s["files"], diagnosis_windows(res, window_s))):
        t = np.asarray(t, float)
        flagged = [dict(w) for w in flagged_all if w["file"] == path]
        label = "final" + (" (+" + ", ".join(res.added) + ")" if res.added else " (no effect added)")
        series = {c: [(np.asarray(before[c], float), "#d62728", "baseline"), (np.asarray(after[c], float), "#1f77b4", label)] for c in s["data"][k].channels}
        body.append(f"<h2>{_html.escape(str(path))}</h2><p class=\"note\">red: baseline residual, blue: {_html.escape(label)}; "
                    f"{len(wins)} windows of {window_s:g} s; orange marks above: where the report finds the failure ({len(flagged)})</p>")
        if t.size >= 2:
            body.append(_residual_svg(k, t, series, wins, "dwin", flagged))
        logs.append({"file": str(path), "channels": list(series), "windows": wins, "flagged": flagged})
    notes = [f"verdict: {res.status}; effects added: {', '.join(res.added) or 'none'}. One-step residuals (predicted - measured); "
             "hover or tab to a window for each channel's rms (in its unit, and over its expected noise: 1 is the noise level)."]
    return _page(title, notes, "".join(body), {"kind": "diagnose", "status": str(res.status), "logs": logs})
