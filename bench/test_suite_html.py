#!/usr/bin/python3
"""Checks of the bench suite's HTML page (bench/suite_html.py, `run_suite.py --html`; issue 19).

    /usr/bin/python3 bench/test_suite_html.py [--chromium]

Without --chromium (a second or two): the ratio colours at 0.5x, 1x and 2x; a page rendered from
hand-made summaries shows each cell's ATE, its ratio to KLT and the target's verdict (met at
0.50x <= 0.7x, missed at 2.50x), the lost runs, escaped names and no script or outside link;
`run_suite.py --table-only --html` on a hand-made OUT folder (two sequences, klt and superpoint,
one run each) writes a page whose ratio is the two result files' ATEs divided; an unwritable
--html path exits 2 naming it before anything runs; the xfeat config written for a relative OUT
names weight files that resolve from its own folder.
With --chromium: the same page loaded in headless Chromium (network cut off) has every section
and plot, and the browser logs no console message; exits 77 (skipped) when Chromium is absent.
Exits non-zero on a failure.
"""

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import suite_html  # noqa: E402

FAILURES = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        FAILURES.append(what)


def summary(sequence, preset, frontend, mode, ate, failures=0, runs=1):
    return {"sequence": sequence, "preset": preset, "frontend": frontend, "mode": mode, "runs": runs,
            "requested_runs": 1, "completed": runs, "failures": failures, "ate_posyaw_m": ate, "ate_se3_m": ate,
            "rpe_m": 0.01, "hz": 12.5, "frontend_ms": 20.0, "optimisation_ms": 30.0, "latency_ms": 80.0,
            "load_avg": 1.5}


def ratio_to_klt(summaries):
    def ratio(s):
        if s["frontend"] == "klt" or s["ate_posyaw_m"] is None:
            return None
        base = [b for b in summaries if b["frontend"] == "klt" and b["sequence"] == s["sequence"] and
                b["mode"] == s["mode"]]
        return s["ate_posyaw_m"] / base[0]["ate_posyaw_m"] if base and base[0]["ate_posyaw_m"] else None
    return ratio


def check_colours():
    check(suite_html.ratio_color(1.0) == "#ffffff", f"1x is white ({suite_html.ratio_color(1.0)})")
    check(suite_html.ratio_color(0.5) == "#63be7b", f"0.5x is full green ({suite_html.ratio_color(0.5)})")
    check(suite_html.ratio_color(0.1) == "#63be7b", "below 0.5x stays full green")
    check(suite_html.ratio_color(2.0) == "#f8696b", f"2x is full red ({suite_html.ratio_color(2.0)})")
    r, g, b = (int(suite_html.ratio_color(2 ** 0.5)[i:i + 2], 16) for i in (1, 3, 5))
    check(r == 252 and g == 180 and b == 181, f"1.41x is half way to red ({r}, {g}, {b})")


def check_rendered_page():
    summaries = [summary("V101<dark>", "dark", "klt", "mono", 0.040),
                 summary("V101<dark>", "dark", "superpoint", "mono", 0.020),
                 summary("V101<dark>", "dark", "hybrid", "mono", 0.100, failures=2),
                 summary("V101_normal", "normal", "klt", "mono", 0.010),
                 summary("V101_normal", "normal", "superpoint", "mono", None, failures=1),
                 summary("V101_normal", "normal", "klt", "stereo", 0.008)]
    page = suite_html.render(summaries, ratio_to_klt(summaries), {"dark": 0.7, "normal": 1.1}, "test command")
    check("V101&lt;dark&gt;" in page and "V101<dark>" not in page, "sequence names are escaped")
    check("<script" not in page, "no script")
    check(page.find("http") == page.find("http://www.w3.org/2000/svg\""), "no outside link")
    for id_ in ("section-mono", "matrix-mono", "plot-ratio-mono", "section-stereo", "matrix-stereo", "all-cells"):
        check(f'id="{id_}"' in page, f"id {id_}")
    check('style="background:#63be7b"><b>0.020</b> m<br>0.50x KLT &#10003;' in page,
          "superpoint at 0.50x: green, target met")
    check('style="background:#f8696b"><b>0.100</b> m<br>2.50x KLT &#10007;' in page,
          "hybrid at 2.50x: red, target missed")
    check('<b class="bad">2 lost</b>' in page, "the hybrid's two losses are shown")
    check("<b>failed</b>" in page, "a cell without an ATE says failed")
    # Stereo has only KLT: no dot plot there, no learned cells with runs.
    check('id="plot-ratio-stereo"' not in page, "no ratio plot without learned runs")
    dots = re.findall(r'<circle cx="[0-9.]+" cy="[0-9.]+" r="4.5" fill="#[0-9a-f]+"><title>([a-z]+) ([0-9.]+)x</title>',
                      page)
    check(sorted(dots) == [("hybrid", "2.50"), ("superpoint", "0.50")], f"the dot plot's points {dots}")


def write_result(out, sequence, frontend, mode, ate):
    d = os.path.join(out, sequence, frontend, mode)
    os.makedirs(d, exist_ok=True)
    stats = {"failures": 0, "frontend_losses": 0, "final_status": "tracking", "processed_hz": 10.0,
             "initialised_t": "1.0", "first_frame_t": "0.0",
             "timings": {"front end": {"mean_ms": 10.0}, "optimisation": {"mean_ms": 20.0},
                         "latency": {"median_ms": 50.0}}}
    with open(os.path.join(d, "run1.result.json"), "w") as f:
        json.dump({"frontend": frontend, "mode": mode, "tag": "run1", "exit_code": 0, "wall_s": 1.0,
                   "load_avg_1min": [1.0, 1.0], "command": "made by hand", "stats": stats, "ate_posyaw": ate,
                   "ate_se3": ate, "complete": True}, f)


def make_out(tmp):
    suite = os.path.join(tmp, "suite.yaml")
    with open(suite, "w") as f:
        f.write("sequences:\n  - {name: A_dark, preset: dark, duration_s: 10}\n"
                "  - {name: B_normal, preset: normal, duration_s: 10}\n")
    out = os.path.join(tmp, "out")
    for seq, klt, sp in (("A_dark", 0.050, 0.030), ("B_normal", 0.020, 0.025)):
        write_result(out, seq, "klt", "stereo", klt)
        write_result(out, seq, "superpoint", "stereo", sp)
    return suite, out


def run_suite(suite, out, html, *extra):
    cmd = ["/usr/bin/python3", os.path.join(HERE, "run_suite.py"), "--suite", suite, "--sequences",
           os.path.join(os.path.dirname(out), "no_sequences"), "--out", out, "--table-only", "--runs", "1",
           "--modes", "stereo", "--frontends", "klt,superpoint", "--no-real", "--html", html, *extra]
    return subprocess.run(cmd, capture_output=True, text=True)


def check_run_suite(tmp):
    suite, out = make_out(tmp)
    html = os.path.join(tmp, "pages", "suite.html")
    p = run_suite(suite, out, html)
    check(p.returncode == 0, f"run_suite.py --table-only --html exits 0 ({p.returncode}: {p.stderr[-300:]})")
    if p.returncode != 0:
        return None
    with open(html) as f:
        page = f.read()
    check(f"{0.030 / 0.050:.2f}x KLT &#10003;" in page, "A_dark: 0.60x KLT, target 0.7x met")
    check(f"{0.025 / 0.020:.2f}x KLT &#10007;" in page, "B_normal: 1.25x KLT, target 1.1x missed")
    check('id="matrix-stereo"' in page and 'id="matrix-mono"' not in page, "a matrix for stereo only")

    # --omit-empty (the tables of docs/benchmarks.md): a requested cell without results (xfeat here)
    # is left out of the markdown and counted under it; without the flag it is a row of dashes.
    md = os.path.join(tmp, "table.md")
    for omit in (False, True):
        extra = ["--frontends", "klt,superpoint,xfeat", "--markdown", md] + (["--omit-empty"] if omit else [])
        p = run_suite(suite, out, html, *extra)
        with open(md) as f:
            table = f.read()
        rows = [l for l in table.splitlines() if l.startswith("| A_dark") or l.startswith("| B_normal")]
        check(p.returncode == 0 and len(rows) == (4 if omit else 6),
              f"--omit-empty={omit}: {len(rows)} rows ({p.returncode}: {p.stderr[-200:]})")
        check(("| xfeat |" in table) != omit, f"--omit-empty={omit}: xfeat rows present: {'| xfeat |' in table}")
        check(("2 of the 6 requested cells have no result yet" in table) == omit,
              f"--omit-empty={omit}: the count of left-out cells")

    unwritable = os.path.join(tmp, "a_file", "suite.html")
    with open(os.path.join(tmp, "a_file"), "w") as f:
        f.write("not a folder")
    p = run_suite(suite, out, unwritable)
    check(p.returncode == 2 and unwritable in p.stderr and "cannot be written" in p.stderr,
          f"an unwritable --html exits 2 naming it ({p.returncode}: {p.stderr.strip()[-200:]})")
    check("|" not in p.stdout, "... before the table is made")
    return html


def find_chromium():
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return None


def check_in_chromium(chromium, html, tmp):
    # A copy with a script that reports, once loaded, which ids and plots the browser has.
    with open(html) as f:
        page = f.read()
    probe = ("<script>window.addEventListener('load',function(){var p=document.createElement('pre');"
             "p.id='page-check';p.textContent=JSON.stringify({ids:Array.from(document.querySelectorAll('[id]'))"
             ".map(function(e){return e.id;}),svgs:Array.from(document.querySelectorAll('svg')).map(function(s)"
             "{var r=s.getBoundingClientRect();return [s.id,r.width,r.height,s.querySelectorAll('circle').length];})});"
             "document.body.appendChild(p);});</script>")
    copy = os.path.join(tmp, "checked_suite.html")
    with open(copy, "w") as f:
        f.write(page.replace("<head>", "<head>" + probe, 1))
    p = subprocess.run(["timeout", "180", chromium, "--headless", "--disable-gpu", "--no-sandbox", "--no-first-run",
                        "--host-resolver-rules=MAP * ~NOTFOUND", f"--user-data-dir={tmp}/profile",
                        "--enable-logging=stderr", "--v=0", "--virtual-time-budget=10000", "--dump-dom",
                        "file://" + copy], capture_output=True, text=True)
    check(p.returncode == 0, f"chromium exits 0 ({p.returncode})")
    console = [line for line in p.stderr.splitlines() if ":CONSOLE" in line or "Page load failed" in line]
    check(not console, f"no console message or load failure ({console[:3]})")
    m = re.search(r'<pre id="page-check">(.*?)</pre>', p.stdout, re.S)
    check(m is not None, "the page finished loading")
    if m is None:
        return
    report = json.loads(m.group(1).replace("&quot;", '"').replace("&lt;", "<").replace("&gt;", ">")
                        .replace("&amp;", "&"))
    for id_ in ("section-stereo", "matrix-stereo", "section-all", "all-cells", "plot-ratio-stereo"):
        check(id_ in report["ids"], f"the browser has id {id_}")
    plots = {s[0]: s for s in report["svgs"]}
    plot = plots.get("plot-ratio-stereo")
    check(plot is not None and plot[1] > 100 and plot[2] > 100 and plot[3] >= 3,
          f"the ratio plot has a size and its two dots and a legend dot ({plot})")


def check_xfeat_config_paths(tmp):
    """The xfeat config run_suite.py writes into OUT/configs names weights that resolve from that
    folder (a config's relative paths resolve against its own folder) also when OUT is relative:
    with `--out build/...` it named `build/.../weights/...`, which the run looked up under
    OUT/configs/build/... and exited 1 on every xfeat run."""
    import argparse
    import run_suite
    cwd = os.getcwd()
    os.chdir(tmp)
    try:
        rel_out = os.path.join("rel", "out")
        os.makedirs(os.path.join(rel_out, "weights"))
        for name in ("xfeat.safetensors", "lighterglue_l3.safetensors"):  # present: nothing to convert
            open(os.path.join(rel_out, "weights", name), "w").close()
        args = argparse.Namespace(out=rel_out, shared_weights=os.path.join(tmp, "absent"))
        config = run_suite.config_for(args, "xfeat", "mono", False)
        text = open(config).read()
        named = re.findall(r'^(?:xfeat|lighterglue)_weight_path: "([^"]+)"', text, re.M)
        check(len(named) == 2, f"the xfeat config names both weight files ({named})")
        for path in named:
            resolved = os.path.join(os.path.dirname(os.path.abspath(config)), path)
            check(os.path.exists(resolved), f"{path} resolves from the config's folder")
    finally:
        os.chdir(cwd)


def main():
    tmp = tempfile.mkdtemp(prefix="suite_html_")
    try:
        if "--chromium" in sys.argv[1:]:
            chromium = find_chromium()
            if chromium is None:
                print("SKIP: headless Chromium is not installed (scripts/install_deps.sh installs Debian's chromium): "
                      "the suite page is not rendered")
                return 77
            html = check_run_suite(tmp)
            if html:
                check_in_chromium(chromium, html, tmp)
        else:
            check_colours()
            check_rendered_page()
            check_run_suite(tmp)
            check_xfeat_config_paths(tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if FAILURES:
        print(f"{len(FAILURES)} check(s) failed")
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
