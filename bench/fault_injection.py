#!/usr/bin/python3
"""Fault-injection benchmark (issue 17, `make bench-faults`).

Takes one clean simulated sequence (EuRoC folder, `supervins sim`), makes a copy of it per fault
(images hard-linked or symlinked unless the fault changes them), runs `supervins run` on each in
mono+IMU and stereo+IMU with each front end asked for, and reports per fault and run:

- the exit code (0 good, 3 finished but unreliable: ended lost, lost too long, never initialised;
  anything else, or a signal, is a crash),
- the ATE (posyaw, tracked poses only) and its ratio to the clean run,
- the time to recover: from the fault's end until the estimator is tracking again (the status
  file `<out>.status.csv`; 0 when it never stopped tracking),
- frames lost: frames in the fault window plus recovery that got no tracked pose,
- a verdict: `ok`, `crash`, `silent-wrong` (exit 0 with an ATE above 3x the clean run's and
  2 cm above it: a wrong answer presented as good), `slow-recovery` (more than 2 s after the
  fault's end for the faults the issue's target covers).

Writes JSON (--json) and a Markdown table (stdout and --markdown). Exits 1 with --check when a
verdict is not `ok`.

  /usr/bin/python3 bench/fault_injection.py --supervins build/bin/supervins --out build/bench-faults
"""

import argparse
import json
import math
import os
import random
import shutil
import subprocess
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIGS = {
    ("klt", "mono"): "config/sim_mono_imu.yaml",
    ("klt", "stereo"): "config/sim_stereo_imu.yaml",
    ("superpoint", "mono"): "config/sim_mono_imu_superpoint.yaml",
    ("superpoint", "stereo"): "config/sim_stereo_imu_superpoint.yaml",
    ("hybrid", "mono"): "config/sim_mono_imu_hybrid.yaml",
    ("hybrid", "stereo"): "config/sim_stereo_imu_hybrid.yaml",
}
RECOVERY_TARGET_S = 2.0


# ---- reading and writing the EuRoC folder ---------------------------------------------------

def read_rows(path):
    header, rows = [], []
    with open(path) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                header.append(line)
            else:
                rows.append(line.rstrip("\n").split(","))
    return header, rows


def write_rows(path, header, rows):
    if os.path.islink(path):
        os.remove(path)
    with open(path, "w") as f:
        f.writelines(header)
        for r in rows:
            f.write(",".join(r) + "\n")


def copy_sequence(clean, out):
    """A copy whose files are links into `clean`: a fault replaces the files it changes."""
    if os.path.exists(out):
        shutil.rmtree(out)
    for root, _dirs, files in os.walk(clean):
        rel = os.path.relpath(root, clean)
        os.makedirs(os.path.join(out, rel), exist_ok=True)
        for name in files:
            src = os.path.join(root, name)
            dst = os.path.join(out, rel, name)
            if name.endswith(".csv") or name.endswith(".yaml"):
                shutil.copyfile(src, dst)
            else:
                os.symlink(os.path.abspath(src), dst)


def cam_rows(seq, cam):
    return read_rows(os.path.join(seq, "mav0", cam, "data.csv"))


def t_of(row):
    return int(row[0])


# ---- the faults -----------------------------------------------------------------------------
# Each takes (sequence copy, t0 [ns], rng) and changes the copy; returns the fault window
# (begin, end) [s after t0] over which tracking may suffer, and whether the 2 s recovery target
# applies.

def imu_gap(begin, length):
    def apply(seq, t0, _rng):
        path = os.path.join(seq, "mav0", "imu0", "data.csv")
        header, rows = read_rows(path)
        a, b = t0 + int(begin * 1e9), t0 + int((begin + length) * 1e9)
        write_rows(path, header, [r for r in rows if not a <= t_of(r) < b])
        return begin, begin + length, True
    return apply


def drop_frames(begin, length):
    def apply(seq, t0, _rng):
        a, b = t0 + int(begin * 1e9), t0 + int((begin + length) * 1e9)
        for cam in ("cam0", "cam1"):
            path = os.path.join(seq, "mav0", cam, "data.csv")
            if not os.path.exists(path):
                continue
            header, rows = read_rows(path)
            write_rows(path, header, [r for r in rows if not a <= t_of(r) < b])
        return begin, begin + length, True
    return apply


def timestamp_jitter(sigma_s):
    def apply(seq, _t0, rng):
        for cam in ("cam0", "cam1"):
            path = os.path.join(seq, "mav0", cam, "data.csv")
            if not os.path.exists(path):
                continue
            header, rows = read_rows(path)
            # The same jitter on both cameras (one trigger), kept in order.
            if cam == "cam0":
                jitter = [int(rng.gauss(0.0, sigma_s) * 1e9) for _ in rows]
            out, previous = [], None
            for r, j in zip(rows, jitter):
                t = t_of(r) + j
                if previous is not None and t <= previous:
                    t = previous + 1000
                previous = t
                out.append([str(t), r[1]])
            write_rows(path, header, out)
        return 0.0, 0.0, True
    return apply


def replace_images(begin, length, make, both_cameras=True):
    """Replaces the image files of frames in [begin, begin + length) by make(path, image_path)."""
    def apply(seq, t0, _rng):
        a, b = t0 + int(begin * 1e9), t0 + int((begin + length) * 1e9)
        for cam in ("cam0", "cam1") if both_cameras else ("cam0",):
            csv = os.path.join(seq, "mav0", cam, "data.csv")
            if not os.path.exists(csv):
                continue
            _header, rows = read_rows(csv)
            for r in rows:
                if a <= t_of(r) < b:
                    path = os.path.join(seq, "mav0", cam, "data", r[1])
                    original = os.path.realpath(path)
                    os.remove(path)
                    make(original, path)
        return begin, begin + length, True
    return apply


def png_of(value):
    def make(original, path):
        import cv2  # python3-opencv
        image = cv2.imread(original, cv2.IMREAD_UNCHANGED)
        image[:] = value
        cv2.imwrite(path, image)
    return make


def corrupt(original, path):
    with open(original, "rb") as f:
        data = bytearray(f.read())
    # A truncated file with garbage after the header: what a disk or a transfer error leaves.
    data = data[:64] + bytes(random.Random(len(data)).getrandbits(8) for _ in range(256))
    with open(path, "wb") as f:
        f.write(data)


def half_size(original, path):
    import cv2
    image = cv2.imread(original, cv2.IMREAD_UNCHANGED)
    cv2.imwrite(path, cv2.resize(image, (image.shape[1] // 2, image.shape[0] // 2)))


def imu_values(begin, rows_changed, value):
    def apply(seq, t0, _rng):
        path = os.path.join(seq, "mav0", "imu0", "data.csv")
        header, rows = read_rows(path)
        a = t0 + int(begin * 1e9)
        changed = 0
        for r in rows:
            if t_of(r) >= a and changed < rows_changed:
                r[4] = value  # accelerometer x
                changed += 1
        write_rows(path, header, rows)
        return begin, begin + 0.05, True
    return apply


def late_imu(delay):
    def apply(seq, t0, _rng):
        path = os.path.join(seq, "mav0", "imu0", "data.csv")
        header, rows = read_rows(path)
        a = t0 + int(delay * 1e9)
        write_rows(path, header, [r for r in rows if t_of(r) >= a])
        return 0.0, delay, True
    return apply


def short_cam1(end):
    def apply(seq, t0, _rng):
        path = os.path.join(seq, "mav0", "cam1", "data.csv")
        if not os.path.exists(path):
            return end, end, True
        header, rows = read_rows(path)
        write_rows(path, header, [r for r in rows if t_of(r) < t0 + int(end * 1e9)])
        return end, end, True
    return apply


def faults():
    out = {}
    for length in (0.05, 0.1, 1.0):
        for begin in (5.0, 9.5, 14.0):
            out[f"imu_gap_{int(length * 1000)}ms_at_{begin:g}s"] = imu_gap(begin, length)
    out["dropped_frames_0.5s_at_8s"] = drop_frames(8.0, 0.5)
    out["timestamp_jitter_1ms"] = timestamp_jitter(0.001)
    out["black_frames_0.5s_at_8s"] = replace_images(8.0, 0.5, png_of(0))
    out["saturated_frames_0.5s_at_8s"] = replace_images(8.0, 0.5, png_of(255))
    out["corrupt_images_0.25s_at_8s"] = replace_images(8.0, 0.25, corrupt)
    out["wrong_size_images_0.25s_at_8s"] = replace_images(8.0, 0.25, half_size)
    out["nan_imu_rows_at_8s"] = imu_values(8.0, 5, "nan")
    out["absurd_imu_rows_at_8s"] = imu_values(8.0, 5, "1e30")
    out["late_imu_5s"] = late_imu(5.0)
    out["short_cam1_ends_at_10s"] = short_cam1(10.0)
    return out


# ---- running and scoring --------------------------------------------------------------------

def run(cmd, log):
    with open(log, "w") as f:
        return subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT).returncode


def ate(supervins, gt, est, out_json, log):
    rc = run([supervins, "eval", "--gt", gt, "--est", est, "--align", "posyaw", "--json", out_json], log)
    if rc != 0 or not os.path.exists(out_json):
        return None
    with open(out_json) as f:
        return json.load(f)["ate"]["translation_m"]["rmse"]


def read_status(path):
    rows = []
    if not os.path.exists(path):
        return rows
    with open(path) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            fields = line.split(",")
            rows.append((int(fields[0]), fields[1]))
    return rows


def recovery(status, t0, window_end):
    """(seconds after window_end until tracking again, frames without a tracked pose in the fault
    window and recovery); recovery None when never tracking again."""
    end_ns = t0 + int(window_end * 1e9)
    lost_after = [t for t, s in status if s != "tracking" and t >= end_ns]
    back = end_ns
    if lost_after:
        later = [t for t, s in status if s == "tracking" and t > lost_after[-1]]
        if not later:
            return None, None, None
        back = later[0]
    tracked = {t for t, s in status if s == "tracking"}
    return max(0.0, (back - end_ns) / 1e9), tracked, back


def score(args, name, fault_window, seq, frontend, mode, clean_ate, t0, out_dir):
    tag = f"{name}.{frontend}.{mode}"
    traj = os.path.join(out_dir, tag + ".tum")
    stats = os.path.join(out_dir, tag + ".json")
    cmd = [args.supervins, "run", "--dataset", seq, "--config", os.path.join(REPO, CONFIGS[(frontend, mode)]),
           "--frontend", frontend, "--" + mode, "--out", traj, "--stats", stats, "--progress", "0"]
    start = time.time()
    rc = run(cmd, os.path.join(out_dir, tag + ".run.log"))
    result = {"fault": name, "frontend": frontend, "mode": mode, "exit_code": rc, "wall_s": time.time() - start}
    gt = os.path.join(seq, "mav0", "state_groundtruth_estimate0", "data.csv")
    if rc in (0, 3) and os.path.exists(traj):
        result["ate_m"] = ate(args.supervins, gt, traj, os.path.join(out_dir, tag + ".eval.json"),
                              os.path.join(out_dir, tag + ".eval.log"))
    if os.path.exists(stats):
        with open(stats) as f:
            s = json.load(f)
        result.update({k: s.get(k) for k in ("failures", "final_status", "lost_seconds", "poses")})
        result["skipped"] = s.get("skipped")
    begin, end, targeted = fault_window
    status = read_status(traj + ".status.csv")
    frames = [t_of(r) for r in read_rows(os.path.join(seq, "mav0", "cam0", "data.csv"))[1]]
    rec = recovery(status, t0, end) if status else (None, None, None)
    if rec[0] is None:
        result["recovery_s"] = None
        result["frames_lost"] = None
    else:
        result["recovery_s"] = rec[0]
        tracked, back = rec[1], rec[2]
        a = t0 + int(begin * 1e9)
        result["frames_lost"] = sum(1 for t in frames if a <= t <= max(back, t0 + int(end * 1e9)) and t not in tracked)
    verdict = "ok"
    if rc not in (0, 3):
        verdict = "crash"
    elif rc == 0 and result.get("ate_m") is not None and clean_ate is not None and \
            result["ate_m"] > 3.0 * clean_ate and result["ate_m"] > clean_ate + 0.02:
        verdict = "silent-wrong"
    elif targeted and (result["recovery_s"] is None or result["recovery_s"] > RECOVERY_TARGET_S):
        verdict = "slow-recovery"
    result["verdict"] = verdict
    if clean_ate and result.get("ate_m") is not None:
        result["ate_ratio"] = result["ate_m"] / clean_ate
    print(f"{tag}: exit {rc}, ATE {result.get('ate_m')}, recovery {result.get('recovery_s')}, {verdict}, "
          f"{result['wall_s']:.0f} s", file=sys.stderr, flush=True)
    return result


def fmt(v, spec):
    return "-" if v is None else format(v, spec)


def markdown(results, clean):
    lines = ["| fault | front end | mode | exit | ATE [m] | x clean | recovery [s] | frames lost | verdict |",
             "|---|---|---|---|---|---|---|---|---|"]
    for (fe, mode), r in sorted(clean.items()):
        lines.append(f"| (clean) | {fe} | {mode} | {r['exit_code']} | {fmt(r.get('ate_m'), '.4f')} | 1.00 | - | - | "
                     f"{r['verdict']} |")
    for r in results:
        lines.append(f"| {r['fault']} | {r['frontend']} | {r['mode']} | {r['exit_code']} | "
                     f"{fmt(r.get('ate_m'), '.4f')} | {fmt(r.get('ate_ratio'), '.2f')} | "
                     f"{fmt(r.get('recovery_s'), '.2f')} | {fmt(r.get('frames_lost'), 'd')} | {r['verdict']} |")
    return "\n".join(lines) + "\n"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--supervins", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--sequence", help="clean EuRoC folder (default: simulate 20 s of the normal preset)")
    p.add_argument("--duration", type=float, default=20.0)
    p.add_argument("--frontends", default="klt", help="comma-separated: klt, superpoint, hybrid")
    p.add_argument("--modes", default="mono,stereo")
    p.add_argument("--faults", default="", help="comma-separated subset (default: all)")
    p.add_argument("--json")
    p.add_argument("--markdown")
    p.add_argument("--check", action="store_true", help="exit 1 unless every verdict is ok")
    args = p.parse_args()
    os.makedirs(args.out, exist_ok=True)
    clean_seq = args.sequence or os.path.join(args.out, "clean")
    if not args.sequence and not os.path.exists(os.path.join(clean_seq, "mav0")):
        rc = run([args.supervins, "sim", "--preset", "normal", "--duration", str(args.duration), "--out", clean_seq,
                  "--overwrite"], os.path.join(args.out, "sim.log"))
        if rc != 0:
            sys.exit(f"supervins sim failed (exit {rc}); see {os.path.join(args.out, 'sim.log')}")
    t0 = t_of(cam_rows(clean_seq, "cam0")[1][0])
    selected = faults()
    if args.faults:
        names = args.faults.split(",")
        unknown = [n for n in names if n not in selected]
        if unknown:
            sys.exit(f"unknown faults {unknown}; known: {sorted(selected)}")
        selected = {n: selected[n] for n in names}
    runs_dir = os.path.join(args.out, "runs")
    os.makedirs(runs_dir, exist_ok=True)
    combos = [(fe, m) for fe in args.frontends.split(",") for m in args.modes.split(",")]
    for combo in combos:
        if combo not in CONFIGS:
            sys.exit(f"no config for front end {combo[0]} in mode {combo[1]}")
    clean = {}
    for fe, mode in combos:
        clean[(fe, mode)] = score(args, "clean", (0.0, 0.0, False), clean_seq, fe, mode, None, t0, runs_dir)
    results = []
    rng = random.Random(17)
    for name, apply in selected.items():
        seq = os.path.join(args.out, "sequences", name)
        copy_sequence(clean_seq, seq)
        window = apply(seq, t0, rng)
        for fe, mode in combos:
            results.append(score(args, name, window, seq, fe, mode, clean[(fe, mode)].get("ate_m"), t0, runs_dir))
        shutil.rmtree(seq)
    table = markdown(results, clean)
    print(table)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(table)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"clean": [dict(v, frontend=k[0], mode=k[1]) for k, v in clean.items()], "runs": results}, f,
                      indent=1)
    bad = [r for r in results if r["verdict"] != "ok"]
    if args.check and bad:
        sys.exit(f"{len(bad)} runs missed the fault-handling targets")


if __name__ == "__main__":
    main()
