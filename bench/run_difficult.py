#!/usr/bin/python3
"""The difficult-motion benchmark (issue 21): every sequence of bench/suites/sim_difficult.yaml,
mono + IMU and stereo + IMU, the KLT front end with the shipped configs, each run
`supervins run --deterministic --states` (one thread, the same trajectory on every run, so one
run per cell), scored by bench/drift_analysis.py: ATE after a 4-DoF alignment, Sim(3) scale, the
heading drift after aligning on the first seconds only, and the bias errors against the
simulator's true biases, with a plot of the errors over time per cell.

Writes OUT/<sequence>_<mode>/{run.tum,states.csv,drift.json,drift.png,log.txt}, OUT/results.json
(every cell) and the Markdown table (--markdown); with --images DIR also copies each plot to
DIR/drift_<sequence>_<mode>.png (lower case) for the docs to show. Sequences missing under
--sequences are generated first (`supervins sim --suite`, which skips the ones already written).

  /usr/bin/python3 bench/run_difficult.py --supervins build/bin/supervins \\
      --sequences build/sim-difficult --out build/bench-difficult --markdown build/bench-difficult/table.md

Exit status: 0 every cell ran; 1 a run or its scoring failed (the message names the cell and its
log) or an input is missing; 2 a bad command line.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "bench"))
from run_klt_suite import load_suite  # noqa: E402  (the suite reader the KLT benchmark uses)
MODES = ("mono", "stereo")


def run_cell(args, seq, mode, out):
    os.makedirs(out, exist_ok=True)
    seq_dir = os.path.join(args.sequences, seq)
    gt = os.path.join(seq_dir, "mav0", "state_groundtruth_estimate0", "data.csv")
    cmd = [args.supervins, "run", "--dataset", seq_dir, "--config", os.path.join(ROOT, "config", f"sim_{mode}_imu.yaml"),
           "--deterministic", f"--{mode}", "--progress", "0", "--out", os.path.join(out, "run.tum"),
           "--states", os.path.join(out, "states.csv")] + args.run_arg
    with open(os.path.join(out, "log.txt"), "w") as log:
        rc = subprocess.call(cmd, stdout=log, stderr=subprocess.STDOUT)
    if rc != 0:
        raise RuntimeError(f"{seq} {mode}: supervins run exited {rc} (see {out}/log.txt)")
    score = subprocess.run([sys.executable, os.path.join(ROOT, "bench", "drift_analysis.py"), "--gt", gt,
                            "--est", os.path.join(out, "run.tum"), "--states", os.path.join(out, "states.csv"),
                            "--plot", os.path.join(out, "drift.png"), "--label", f"{seq} {mode} KLT"],
                           capture_output=True, text=True)
    if score.returncode != 0:
        raise RuntimeError(f"{seq} {mode}: drift_analysis.py failed: {score.stderr.strip()}")
    result = json.loads(score.stdout)
    with open(os.path.join(out, "drift.json"), "w") as f:
        json.dump(result, f, indent=2)
    return result


def num(value, spec):
    """A figure as the table shows it; "-" where drift_analysis had none (e.g. a bias error after
    10 s of a shorter run)."""
    return "-" if value is None else format(value, spec)


def table(rows, image_prefix):
    lines = ["| sequence | mode | ATE posyaw [m] | Sim(3) scale | yaw drift end / largest [deg] "
             "| gyro-bias error RMS [deg/s] | accel-bias error RMS [m/s^2] | plot |",
             "|---|---|---|---|---|---|---|---|"]
    for seq, mode, r in rows:
        plot = f"[plot]({image_prefix}drift_{seq.lower()}_{mode}.png)" if image_prefix is not None else "drift.png"
        lines.append(f"| {seq} | {mode} | {num(r.get('ate_posyaw_m'), '.4f')} | {num(r.get('sim3_scale'), '.4f')} | "
                     f"{num(r.get('yaw_drift_deg_end'), '+.2f')} / {num(r.get('yaw_drift_deg_max_abs'), '.2f')} | "
                     f"{num(r.get('gyro_bias_err_rmse_after_10s_deg_s'), '.4f')} | "
                     f"{num(r.get('accel_bias_err_rmse_after_10s'), '.3f')} | {plot} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--supervins", required=True, help="the supervins binary")
    p.add_argument("--suite", default=os.path.join(ROOT, "bench", "suites", "sim_difficult.yaml"))
    p.add_argument("--sequences", required=True, help="folder of the suite's sequences (generated when missing)")
    p.add_argument("--out", required=True)
    p.add_argument("--markdown", help="write the table here")
    p.add_argument("--images", help="copy each cell's plot to IMAGES/drift_<sequence>_<mode>.png")
    p.add_argument("--image-prefix", default="images/",
                   help="how the table links the copied plots (relative to the page; with --images)")
    p.add_argument("--modes", default=",".join(MODES), help="comma-separated: mono, stereo")
    p.add_argument("--run-arg", action="append", default=[], help="one more argument for supervins run (repeatable)")
    args = p.parse_args(argv)
    modes = [m for m in args.modes.split(",") if m]
    for m in modes:
        if m not in MODES:
            p.error(f"--modes: '{m}' is not one of {', '.join(MODES)}")
    if not os.path.isfile(args.supervins):
        print(f"{args.supervins}: no such file", file=sys.stderr)
        return 1
    if not os.path.isfile(args.suite):
        print(f"{args.suite}: no such file", file=sys.stderr)
        return 1
    names = [s["name"] for s in load_suite(args.suite)]
    if any(not os.path.isdir(os.path.join(args.sequences, n, "mav0")) for n in names):
        rc = subprocess.call([args.supervins, "sim", "--suite", args.suite, "--out", args.sequences])
        if rc != 0:
            print(f"supervins sim --suite {args.suite} exited {rc}", file=sys.stderr)
            return 1
    rows = []
    try:
        for seq in names:
            for mode in modes:
                out = os.path.join(args.out, f"{seq}_{mode}")
                rows.append((seq, mode, run_cell(args, seq, mode, out)))
                r = rows[-1][2]
                print(f"{seq} {mode}: ATE {num(r.get('ate_posyaw_m'), '.4f')} m", file=sys.stderr)
                if args.images:
                    os.makedirs(args.images, exist_ok=True)
                    shutil.copyfile(os.path.join(out, "drift.png"),
                                    os.path.join(args.images, f"drift_{seq.lower()}_{mode}.png"))
    except RuntimeError as e:
        print(e, file=sys.stderr)
        return 1
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "results.json"), "w") as f:
        json.dump([{"sequence": s, "mode": m, **r} for s, m, r in rows], f, indent=2)
    text = table(rows, args.image_prefix if args.images else None)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(text)
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
