#!/usr/bin/python3
"""Checks of bench/run_difficult.py (the difficult-motion benchmark, issue 21) on a one-sequence
suite of 4 s at half EuRoC resolution, stereo only (a few seconds): it generates the missing
sequence, runs and scores the cell, writes the table (one row, an ATE a clean 4 s flight keeps
under 5 cm), results.json and the plot (copied under --images); a failing run exits 1 naming the
cell and its log; a missing binary exits 1; an unknown mode exits 2.

  /usr/bin/python3 bench/test_run_difficult.py SUPERVINS_BINARY
"""
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
FAILURES = []


def check(ok, what):
    print(("ok    " if ok else "FAIL  ") + what)
    if not ok:
        FAILURES.append(what)


def run(args):
    return subprocess.run([sys.executable, os.path.join(HERE, "run_difficult.py")] + args, capture_output=True,
                          text=True)


def main():
    if len(sys.argv) != 2:
        print("usage: test_run_difficult.py SUPERVINS_BINARY", file=sys.stderr)
        return 2
    binary = sys.argv[1]
    with tempfile.TemporaryDirectory() as tmp:
        suite = os.path.join(tmp, "suite.yaml")
        # EuRoC's calibration halved (as the C++ report tests do): fu fv cu cv.
        cam0 = "{resolution: [376, 240], intrinsics: [229.327, 228.648, 183.358, 123.938]}"
        cam1 = "{resolution: [376, 240], intrinsics: [228.794, 228.067, 189.750, 127.369]}"
        with open(suite, "w") as f:
            f.write("description: run_difficult test\nsequences:\n"
                    f"  - {{name: T, preset: normal, seed: 7, duration_s: 4, rig: {{cam0: {cam0}, cam1: {cam1}}}}}\n")
        seqs, out, images = (os.path.join(tmp, d) for d in ("seqs", "out", "images"))
        table = os.path.join(out, "table.md")
        r = run(["--supervins", binary, "--suite", suite, "--sequences", seqs, "--out", out, "--modes", "stereo",
                 "--markdown", table, "--images", images])
        check(r.returncode == 0, f"a clean run exits 0 (got {r.returncode}: {r.stderr[-400:]})")
        check(os.path.isdir(os.path.join(seqs, "T", "mav0")), "the missing sequence was generated")
        rows = [l for l in open(table).read().splitlines() if l.startswith("| T |")] if os.path.isfile(table) else []
        check(len(rows) == 1, f"one table row for the one cell ({len(rows)})")
        if rows:
            cells = [c.strip() for c in rows[0].strip("|").split("|")]
            check(cells[1] == "stereo", f"the row names the mode ({cells[1]})")
            ate = float(cells[2])
            check(0.0 < ate < 0.05, f"ATE of a clean 4 s stereo flight within 5 cm ({ate})")
            check("(images/drift_t_stereo.png)" in cells[-1], f"the row links its plot ({cells[-1]})")
        results = json.load(open(os.path.join(out, "results.json"))) if os.path.isfile(
            os.path.join(out, "results.json")) else []
        check(len(results) == 1 and results[0].get("mode") == "stereo" and "gyro_bias_err_rmse_after_10s_deg_s" in results[0]
              and results[0].get("ate_posyaw_m") is not None, "results.json holds the cell with its ATE and bias errors")
        check(os.path.getsize(os.path.join(images, "drift_t_stereo.png")) > 1000 if os.path.isfile(
            os.path.join(images, "drift_t_stereo.png")) else False, "the plot was copied under --images")

        bad = run(["--supervins", binary, "--suite", suite, "--sequences", seqs, "--out", os.path.join(tmp, "bad"),
                   "--modes", "stereo", "--run-arg=--frontend", "--run-arg=orb"])
        check(bad.returncode == 1, f"a failing run exits 1 (got {bad.returncode})")
        check("T stereo" in bad.stderr and "log.txt" in bad.stderr, f"and names the cell and its log ({bad.stderr.strip()})")
        missing = run(["--supervins", os.path.join(tmp, "absent"), "--sequences", seqs, "--out", out])
        check(missing.returncode == 1 and "absent" in missing.stderr, f"a missing binary exits 1 naming it ({missing.stderr.strip()})")
        mode = run(["--supervins", binary, "--sequences", seqs, "--out", out, "--modes", "rgbd"])
        check(mode.returncode == 2, f"an unknown mode exits 2 (got {mode.returncode})")
    print(f"{len(FAILURES)} failure(s)")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
