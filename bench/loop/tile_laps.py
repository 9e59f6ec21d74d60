#!/usr/bin/python3
"""Makes a long looping sequence out of one simulated lap (docs/benchmarks.md, "A 30-minute
looping run"): the lap's frames, IMU samples and ground truth repeated with shifted timestamps,
the images hard-linked (no copy: 30 minutes of stereo frames would be ~17 GB otherwise, and the
simulator would need ~2 CPU-hours to render them).

    /usr/bin/python3 bench/loop/loop_trajectories.py lap lap.tum 22
    supervins sim --preset normal --seed 12 --trajectory lap.tum --duration 21 --out lap_sim
    /usr/bin/python3 bench/loop/tile_laps.py --source lap_sim --period 20.5 --duration 1800 --out loop30

The source must fly a motion that repeats after exactly --period seconds (loop_trajectories.py
`lap`) and cover a little more than one period: the script checks that the ground truth at the
end of the period is the pose it started from (within 1 mm and 0.05 deg) and refuses otherwise,
since a jump at the seam would be a fault the estimator sees every lap. What repeats: the images
(rendering noise included) and the IMU samples (their noise and the bias random walk restart each
lap: a bias step of one lap's random walk at every seam, written to stdout).
"""
import argparse
import math
import os
import shutil
import sys

import numpy as np


def read_rows(path):
    """(header lines, rows as lists of strings) of an EuRoC CSV."""
    header, rows = [], []
    with open(path) as f:
        for number, line in enumerate(f, 1):
            line = line.strip()
            if not line:
                continue
            if line.startswith("#"):
                header.append(line)
                continue
            fields = line.split(",")
            try:
                int(fields[0])
            except ValueError:
                sys.exit(f"{path}:{number}: the first field must be a timestamp in ns, not '{fields[0]}'")
            rows.append(fields)
    if not rows:
        sys.exit(f"{path}: no rows")
    return header, rows


def one_lap(rows, t0, period_ns, path):
    lap = [r for r in rows if t0 <= int(r[0]) < t0 + period_ns]
    if int(rows[-1][0]) < t0 + period_ns:
        sys.exit(f"{path}: ends {(int(rows[-1][0]) - t0) / 1e9:.3f} s after the start, before one period "
                 f"({period_ns / 1e9} s): simulate a little more than one lap")
    return lap


def check_seam(gt_rows, t0, period_ns, path):
    """The pose one period after the start must be the starting pose."""
    by_t = {int(r[0]): r for r in gt_rows}
    if t0 + period_ns not in by_t:
        sys.exit(f"{path}: no ground-truth row at exactly one period after the start")
    a = np.array([float(x) for x in by_t[t0][1:8]])
    b = np.array([float(x) for x in by_t[t0 + period_ns][1:8]])
    dp = np.linalg.norm(a[:3] - b[:3])
    dq = abs(float(np.dot(a[3:7], b[3:7])))
    dangle = math.degrees(2 * math.acos(min(1.0, dq)))
    if dp > 1e-3 or dangle > 0.05:
        sys.exit(f"{path}: the motion does not repeat after {period_ns / 1e9} s (the pose one period later "
                 f"is {dp * 1000:.1f} mm and {dangle:.2f} deg away): fly loop_trajectories.py's `lap`")
    bias = np.array([float(x) for x in by_t[t0 + period_ns][11:17]]) - np.array([float(x) for x in by_t[t0][11:17]])
    return dp, dangle, bias


def write_tiled(path, header, lap, t0, period_ns, laps, end_ns, extra=None):
    written = []
    with open(path, "w") as f:
        for line in header:
            f.write(line + "\n")
        for k in range(laps):
            for r in lap:
                t = int(r[0]) + k * period_ns
                if t >= end_ns:
                    break
                fields = [str(t)] + r[1:]
                if extra is not None:
                    fields = extra(fields, r, t)
                f.write(",".join(fields) + "\n")
                written.append((t, r))
    return written


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--source", required=True, help="simulated folder holding mav0/ (a little more than one lap)")
    parser.add_argument("--period", type=float, required=True, help="seconds per lap")
    parser.add_argument("--duration", type=float, required=True, help="seconds of the looping sequence")
    parser.add_argument("--out", required=True, help="output folder (mav0/ is written inside; must not exist)")
    args = parser.parse_args()
    if not args.period > 0 or not args.duration > 0:
        parser.error("--period and --duration must be positive")
    src = os.path.join(args.source, "mav0")
    if not os.path.isdir(src):
        sys.exit(f"{args.source}: no mav0/ folder")
    if os.path.exists(args.out):
        sys.exit(f"{args.out}: exists; remove it first")
    period_ns = round(args.period * 1e9)

    gt_path = os.path.join(src, "state_groundtruth_estimate0", "data.csv")
    imu_path = os.path.join(src, "imu0", "data.csv")
    gt_header, gt_rows = read_rows(gt_path)
    imu_header, imu_rows = read_rows(imu_path)
    cams = sorted(d for d in os.listdir(src) if d.startswith("cam") and os.path.isdir(os.path.join(src, d)))
    if not cams:
        sys.exit(f"{src}: no camN/ folder")
    cam_rows = {c: read_rows(os.path.join(src, c, "data.csv")) for c in cams}
    t0 = int(cam_rows[cams[0]][1][0][0])
    for c in cams:
        if int(cam_rows[c][1][0][0]) != t0:
            sys.exit(f"{src}/{c}/data.csv: starts at another time than {cams[0]}")
    frames = one_lap(cam_rows[cams[0]][1], t0, period_ns, os.path.join(src, cams[0], "data.csv"))
    frame_ns = int(frames[1][0]) - int(frames[0][0])
    if period_ns % frame_ns != 0:
        sys.exit(f"--period {args.period} s is not a whole number of frames ({frame_ns / 1e9} s apart)")
    dp, dangle, bias_step = check_seam(gt_rows, t0, period_ns, gt_path)

    laps = math.ceil(args.duration / args.period)
    end_ns = t0 + round(args.duration * 1e9)
    dst = os.path.join(args.out, "mav0")
    os.makedirs(dst)
    for name in os.listdir(args.source):
        if name != "mav0" and os.path.isfile(os.path.join(args.source, name)):
            shutil.copy(os.path.join(args.source, name), args.out)
    if os.path.isfile(os.path.join(src, "body.yaml")):
        shutil.copy(os.path.join(src, "body.yaml"), dst)
    for sensor, path in (("imu0", imu_path), ("state_groundtruth_estimate0", gt_path)):
        os.makedirs(os.path.join(dst, sensor))
        shutil.copy(os.path.join(src, sensor, "sensor.yaml"), os.path.join(dst, sensor))
        header, rows = (imu_header, imu_rows) if sensor == "imu0" else (gt_header, gt_rows)
        write_tiled(os.path.join(dst, sensor, "data.csv"), header, one_lap(rows, t0, period_ns, path), t0,
                    period_ns, laps, end_ns)
    linked = 0
    for c in cams:
        header, rows = cam_rows[c]
        os.makedirs(os.path.join(dst, c, "data"))
        shutil.copy(os.path.join(src, c, "sensor.yaml"), os.path.join(dst, c))

        def rename(fields, row, t, c=c):
            nonlocal linked
            name = f"{t}.png"
            source_image = os.path.join(src, c, "data", row[1])
            target = os.path.join(dst, c, "data", name)
            try:
                os.link(source_image, target)
            except OSError:
                shutil.copy(source_image, target)  # another file system: copy
            linked += 1
            return [str(t), name]

        write_tiled(os.path.join(dst, c, "data.csv"), header, one_lap(rows, t0, period_ns, c), t0, period_ns,
                    laps, end_ns, rename)
        exposure = os.path.join(src, c, "exposure.csv")
        if os.path.isfile(exposure):
            eh, er = read_rows(exposure)
            write_tiled(os.path.join(dst, c, "exposure.csv"), eh, one_lap(er, t0, period_ns, exposure), t0,
                        period_ns, laps, end_ns)
    with open(os.path.join(args.out, "TILED.txt"), "w") as f:
        f.write(f"{laps} laps of {args.period} s from {os.path.abspath(args.source)} "
                f"({len(frames)} frames per lap and camera), {args.duration} s in all; made by bench/loop/tile_laps.py\n")
    print(f"{args.out}: {laps} laps of {args.period} s ({len(frames)} frames each), {linked} images linked; seam: "
          f"{dp * 1000:.3f} mm, {dangle:.4f} deg; bias step per seam: gyro "
          f"{np.linalg.norm(bias_step[:3]):.2e} rad/s, accel {np.linalg.norm(bias_step[3:]):.2e} m/s^2")


if __name__ == "__main__":
    main()
