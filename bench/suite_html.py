"""The bench suite as one HTML page (issue 19), from bench/run_suite.py's summaries.

Self-contained and static like the C++ reports: inline CSS and SVG, no scripts, no network, the
standard library only. Per mode (mono, stereo): a matrix of sequences x front ends with each
cell's median ATE (posyaw) and its ratio to KLT on the same sequence and mode, coloured on a log
scale (green below 1x, red above; the target of the sequence's preset is marked), then a dot plot
of the ratios; and the full table of every cell (the markdown table's columns).

    import suite_html
    suite_html.write(path, summaries, ratio_of, targets, command)
"""

import html
import math
import os

FRONTEND_ORDER = ("klt", "superpoint", "hybrid", "xfeat")
COLORS = {"superpoint": "#d62728", "hybrid": "#1f77b4", "xfeat": "#2ca02c"}


def _fmt(v, spec=".3f"):
    return "&ndash;" if v is None else format(v, spec)


def ratio_color(r):
    """Background of a ratio cell: white at 1x, green towards 0.5x and below, red towards 2x and above."""
    if r is None:
        return "#f0f0f0"
    x = max(-1.0, min(1.0, math.log2(r)))  # -1 (0.5x) .. 1 (2x)
    if x <= 0:
        g, c = (99, 190, 123), -x
    else:
        g, c = (248, 105, 107), x
    rgb = [round(255 + (t - 255) * c) for t in g]
    return "#{:02x}{:02x}{:02x}".format(*rgb)


def _order(frontends):
    return sorted(frontends, key=lambda f: (FRONTEND_ORDER.index(f) if f in FRONTEND_ORDER else 9, f))


def _cell(s, r, target):
    if s is None:
        return '<td class="empty">&ndash;</td>'
    if s["runs"] == 0:
        return f'<td class="empty">no runs (0/{s.get("requested_runs", 0)})</td>'
    ate = s["ate_posyaw_m"]
    lines = [f'<b>{_fmt(ate)}</b> m' if ate is not None else "<b>failed</b>"]
    style = ""
    if s["frontend"] == "klt":
        lines.append('<span class="small">reference</span>')
    elif r is not None:
        verdict = ""
        if target:
            verdict = " &#10003;" if r <= target else " &#10007;"
            verdict += f' <span class="small">(&le; {target}x)</span>'
        lines.append(f"{r:.2f}x KLT{verdict}")
        style = f' style="background:{ratio_color(r)}"'
    else:
        lines.append('<span class="small">no KLT reference</span>')
    extra = f'{s["runs"]}/{s.get("requested_runs", s["runs"])} runs'
    if s["failures"]:
        extra += f', <b class="bad">{s["failures"]} lost</b>'
    if s.get("hz") is not None:
        extra += f', {s["hz"]:.1f} Hz'
    lines.append(f'<span class="small">{extra}</span>')
    return f"<td{style}>" + "<br>".join(lines) + "</td>"


def _ratio_plot(mode, sequences, cells, ratio_of, targets, frontends):
    """Dot plot: one column per sequence, one dot per learned front end at its ratio (log y)."""
    learned = [f for f in frontends if f != "klt"]
    points = []
    for i, (seq, preset) in enumerate(sequences):
        for f in learned:
            s = cells.get((seq, f, mode))
            r = ratio_of(s) if s else None
            if r is not None and r > 0:
                points.append((i, f, r, preset))
    if not points:
        return ""
    w, h, left, right, top, bottom = 1280, 340, 60, 20, 36, 110
    pw, ph = w - left - right, h - top - bottom
    lo = min(0.25, min(p[2] for p in points) / 1.2)
    hi = max(4.0, max(p[2] for p in points) * 1.2)
    n = max(1, len(sequences))

    def px(i, k=0):
        slot = pw / n
        return left + slot * (i + 0.5) + (k - (len(learned) - 1) / 2) * min(10, slot / (len(learned) + 1))

    def py(r):
        return top + ph * (math.log(hi) - math.log(r)) / (math.log(hi) - math.log(lo))

    svg = [f'<svg xmlns="http://www.w3.org/2000/svg" id="plot-ratio-{mode}" width="{w}" height="{h}" '
           f'viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">',
           f'<rect x="0" y="0" width="{w}" height="{h}" fill="white"/>',
           f'<text x="{w / 2}" y="22" text-anchor="middle" font-size="15" font-weight="bold">'
           f'ATE ratio to KLT, {mode} (log scale)</text>',
           f'<rect x="{left}" y="{top}" width="{pw}" height="{ph}" fill="none" stroke="#333"/>']
    for r in (0.25, 0.5, 0.7, 1.0, 2.0, 4.0, 8.0, 16.0):  # 1.1 (a target) would print over 1
        if lo <= r <= hi:
            y = py(r)
            stroke = "#888" if r == 1.0 else "#e4e4e4"
            svg.append(f'<line x1="{left}" y1="{y:.1f}" x2="{left + pw}" y2="{y:.1f}" stroke="{stroke}"/>')
            svg.append(f'<text x="{left - 6}" y="{y + 4:.1f}" text-anchor="end">{r:g}x</text>')
    for i, (seq, preset) in enumerate(sequences):
        x = px(i)
        svg.append(f'<text x="{x:.1f}" y="{top + ph + 12}" text-anchor="end" '
                   f'transform="rotate(-40 {x:.1f} {top + ph + 12})">{html.escape(seq)}</text>')
        target = targets.get(preset)
        if target:
            y = py(target)
            svg.append(f'<line x1="{x - pw / n / 2 + 2:.1f}" y1="{y:.1f}" x2="{x + pw / n / 2 - 2:.1f}" y2="{y:.1f}" '
                       f'stroke="#2ca02c" stroke-dasharray="4,3"/>')
    for i, f, r, _ in points:
        svg.append(f'<circle cx="{px(i, learned.index(f)):.1f}" cy="{py(r):.1f}" r="4.5" fill="{COLORS.get(f, "#555")}">'
                   f'<title>{html.escape(f)} {r:.2f}x</title></circle>')
    lx = left + pw - 150
    for k, f in enumerate(learned + ["target"]):
        y = top + 16 + 16 * k
        if f == "target":
            svg.append(f'<line x1="{lx}" y1="{y - 4}" x2="{lx + 18}" y2="{y - 4}" stroke="#2ca02c" stroke-dasharray="4,3"/>')
        else:
            svg.append(f'<circle cx="{lx + 9}" cy="{y - 4}" r="4.5" fill="{COLORS.get(f, "#555")}"/>')
        svg.append(f'<text x="{lx + 24}" y="{y}">{html.escape(f)}</text>')
    svg.append("</svg>")
    return "\n".join(svg)


def render(summaries, ratio_of, targets, command, title="SuperVINS bench suite"):
    """The page as a string. `ratio_of(summary)` is the learned/KLT ATE ratio or None."""
    cells = {(s["sequence"], s["frontend"], s["mode"]): s for s in summaries}
    modes = [m for m in ("mono", "stereo") if any(s["mode"] == m for s in summaries)]
    modes += sorted({s["mode"] for s in summaries} - set(modes))
    frontends = _order({s["frontend"] for s in summaries})
    sequences = []
    for s in summaries:
        if (s["sequence"], s["preset"]) not in sequences:
            sequences.append((s["sequence"], s["preset"]))
    out = ['<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">',
           f"<title>{html.escape(title)}</title>",
           "<style>body{font-family:sans-serif;max-width:1340px;margin:24px auto;padding:0 12px;color:#222}"
           "table{border-collapse:collapse;margin:12px 0}td,th{border:1px solid #ccc;padding:4px 8px;"
           "text-align:right;vertical-align:top}th{background:#f4f4f4}td.l,th.l{text-align:left}"
           ".small{font-size:11px;color:#555}.bad{color:#b00}td.empty{color:#999;text-align:center}"
           "section{margin-top:28px}h2{border-bottom:2px solid #ddd;padding-bottom:4px}"
           "code{background:#f4f4f4;padding:1px 4px}svg{border:1px solid #ddd}</style></head><body>",
           f"<h1>{html.escape(title)}</h1>",
           "<p>Median over the runs of each cell. ATE after position + yaw alignment; the colour is the ratio to KLT "
           "on the same sequence and mode (green: lower ATE than KLT, red: higher; white at 1x, full colour at 0.5x "
           "and 2x); &#10003;/&#10007;: the preset's target met or missed.</p>"]
    for mode in modes:
        out.append(f'<section id="section-{mode}"><h2>{html.escape(mode)} + IMU</h2>')
        out.append(f'<table id="matrix-{mode}"><tr><th class="l">sequence</th><th class="l">preset</th>'
                   + "".join(f"<th>{html.escape(f)}</th>" for f in frontends) + "</tr>")
        in_mode = [(q, p) for q, p in sequences if any(cells.get((q, f, mode)) for f in frontends)]
        for seq, preset in in_mode:
            row = [f'<tr><th class="l">{html.escape(seq)}</th><td class="l">{html.escape(str(preset))}</td>']
            for f in frontends:
                s = cells.get((seq, f, mode))
                row.append(_cell(s, ratio_of(s) if s else None, targets.get(preset)))
            out.append("".join(row) + "</tr>")
        out.append("</table>")
        out.append(_ratio_plot(mode, in_mode, cells, ratio_of, targets, frontends))
        out.append("</section>")
    out.append('<section id="section-all"><h2>Every cell</h2><table id="all-cells"><tr>'
               + "".join(f"<th>{h}</th>" for h in ("sequence", "mode", "front end", "runs", "ok", "failures",
                                                   "ATE posyaw [m]", "ATE SE3 [m]", "vs KLT", "RPE 1 m [m]", "Hz",
                                                   "front end [ms]", "optimisation [ms]", "latency [ms]", "load"))
               + "</tr>")
    for s in summaries:
        r = ratio_of(s)
        style = f' style="background:{ratio_color(r)}"' if r is not None else ""
        out.append(f'<tr><td class="l">{html.escape(s["sequence"])}</td><td class="l">{s["mode"]}</td>'
                   f'<td class="l">{html.escape(s["frontend"])}</td>'
                   f'<td>{s["runs"]}/{s.get("requested_runs", s["runs"])}</td><td>{s["completed"]}</td>'
                   f'<td>{s["failures"]}</td><td>{_fmt(s["ate_posyaw_m"])}</td><td>{_fmt(s["ate_se3_m"])}</td>'
                   f'<td{style}>{"&ndash;" if r is None else f"{r:.2f}x"}</td><td>{_fmt(s.get("rpe_m"), ".4f")}</td>'
                   f'<td>{_fmt(s.get("hz"), ".1f")}</td><td>{_fmt(s.get("frontend_ms"), ".1f")}</td>'
                   f'<td>{_fmt(s.get("optimisation_ms"), ".1f")}</td><td>{_fmt(s.get("latency_ms"), ".0f")}</td>'
                   f'<td>{_fmt(s.get("load_avg"), ".1f")}</td></tr>')
    out.append("</table></section>")
    out.append(f'<p class="small">Written by <code>{html.escape(command)}</code>.</p></body></html>')
    return "\n".join(out) + "\n"


def write(path, summaries, ratio_of, targets, command, title="SuperVINS bench suite"):
    """Writes the page atomically (a temporary sibling renamed into place)."""
    text = render(summaries, ratio_of, targets, command, title)
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, path)
