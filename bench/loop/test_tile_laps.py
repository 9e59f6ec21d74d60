#!/usr/bin/python3
"""Checks bench/loop/tile_laps.py on a hand-made EuRoC folder (a 1 s "lap" at 20 Hz, IMU and
ground truth at 200 Hz, 1.2 s long): the tiled sequence has the right length and timestamps,
its images are hard links of the lap's, its IMU and ground truth repeat the lap's rows, and a
source whose motion does not repeat, or that is shorter than a lap, is refused with a message.
Exit 0 when every check holds (ctest bench_tile_laps)."""
import math
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
T0 = 1_600_000_000_000_000_000


def make_source(root, periodic=True, seconds=1.2):
    mav = os.path.join(root, "mav0")
    for sensor in ("cam0", "cam1", "imu0", "state_groundtruth_estimate0"):
        os.makedirs(os.path.join(mav, sensor, "data") if sensor.startswith("cam") else os.path.join(mav, sensor))
        with open(os.path.join(mav, sensor, "sensor.yaml"), "w") as f:
            f.write(f"sensor_type: {sensor}\n")
    for cam in ("cam0", "cam1"):
        with open(os.path.join(mav, cam, "data.csv"), "w") as f, \
                open(os.path.join(mav, cam, "exposure.csv"), "w") as e:
            f.write("#timestamp [ns],filename\n")
            e.write("#timestamp [ns],exposure [ns],gain\n")
            for i in range(int(seconds * 20) + 1):
                t = T0 + i * 50_000_000
                f.write(f"{t},{t}.png\n")
                e.write(f"{t},3000000,1\n")
                with open(os.path.join(mav, cam, "data", f"{t}.png"), "w") as img:
                    img.write(f"frame {i} of {cam}")
    with open(os.path.join(mav, "imu0", "data.csv"), "w") as imu, \
            open(os.path.join(mav, "state_groundtruth_estimate0", "data.csv"), "w") as gt:
        imu.write("#timestamp [ns],w_x,w_y,w_z,a_x,a_y,a_z\n")
        gt.write("#timestamp, p_x, p_y, p_z, q_w, q_x, q_y, q_z, v_x, v_y, v_z, bw_x, bw_y, bw_z, ba_x, ba_y, ba_z\n")
        for i in range(int(seconds * 200) + 1):
            t = T0 + i * 5_000_000
            a = 2 * math.pi * i / 200.0 * (1.0 if periodic else 0.9)
            imu.write(f"{t},{math.sin(a)},0,0,0,0,9.81\n")
            half = a / 2
            gt.write(f"{t},{math.cos(a)},{math.sin(a)},1,{math.cos(half)},0,0,{math.sin(half)},0,0,0,0,0,0,0,0,{i * 1e-6}\n")


def rows(path):
    with open(path) as f:
        return [line.strip().split(",") for line in f if line[0].isdigit()]


def tile(source, out, duration="3.5"):
    return subprocess.run([sys.executable, os.path.join(HERE, "tile_laps.py"), "--source", source, "--period", "1",
                           "--duration", duration, "--out", out], capture_output=True, text=True)


def main():
    failures = []

    def check(condition, what):
        if not condition:
            failures.append(what)

    with tempfile.TemporaryDirectory() as tmp:
        source = os.path.join(tmp, "lap")
        make_source(source)
        out = os.path.join(tmp, "tiled")
        result = tile(source, out)
        check(result.returncode == 0, f"tiling failed: {result.stdout}{result.stderr}")
        if result.returncode == 0:
            cam = rows(os.path.join(out, "mav0", "cam0", "data.csv"))
            check(len(cam) == 70, f"3.5 s at 20 Hz is 70 frames, got {len(cam)}")
            times = [int(r[0]) for r in cam]
            check(all(b - a == 50_000_000 for a, b in zip(times, times[1:])), "frames 50 ms apart throughout")
            check(times[0] == T0, "starts where the lap starts")
            # Frame 25 (t = 1.25 s) is the lap's frame 5, hard-linked under its new name.
            lap_image = os.path.join(source, "mav0", "cam0", "data", f"{T0 + 5 * 50_000_000}.png")
            tiled_image = os.path.join(out, "mav0", "cam0", "data", f"{times[25]}.png")
            check(os.path.exists(tiled_image) and os.stat(tiled_image).st_ino == os.stat(lap_image).st_ino,
                  "images are hard links of the lap's")
            check(cam[25][1] == f"{times[25]}.png", "data.csv names the new file")
            imu = rows(os.path.join(out, "mav0", "imu0", "data.csv"))
            check(len(imu) == 700, f"3.5 s at 200 Hz is 700 IMU rows, got {len(imu)}")
            check(imu[250][1:] == imu[50][1:], "IMU row 2.5 laps in repeats the lap's")
            gt = rows(os.path.join(out, "mav0", "state_groundtruth_estimate0", "data.csv"))
            check(len(gt) == 700 and gt[450][1:] == gt[50][1:], "ground truth repeats the lap's")
            check(len(rows(os.path.join(out, "mav0", "cam1", "exposure.csv"))) == 70, "exposure.csv tiled too")
            check("seam: 0.000 mm" in result.stdout, f"reports the seam: {result.stdout}")
        # A motion that does not repeat after one period is refused.
        broken = os.path.join(tmp, "not_periodic")
        make_source(broken, periodic=False)
        result = tile(broken, os.path.join(tmp, "t2"))
        check(result.returncode != 0 and "does not repeat" in result.stderr,
              f"non-periodic source: {result.returncode} {result.stderr}")
        # A source shorter than one lap is refused.
        short = os.path.join(tmp, "short")
        make_source(short, seconds=0.8)
        result = tile(short, os.path.join(tmp, "t3"))
        check(result.returncode != 0 and "before one period" in result.stderr,
              f"short source: {result.returncode} {result.stderr}")
        # An existing output folder is not overwritten.
        result = tile(source, out)
        check(result.returncode != 0 and "exists" in result.stderr, "existing output refused")
    for f in failures:
        print("FAIL:", f)
    print("bench_tile_laps:", "ok" if not failures else f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
