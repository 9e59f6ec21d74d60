#!/usr/bin/python3
"""A long run with loop closure on, watched from outside (docs/benchmarks.md, "A 30-minute
looping run"; issue 17, item 7): memory (VmRSS), CPU time and frames done, sampled every
--sample seconds from /proc while `supervins run` works through the sequence; then, per minute
of the sequence, the CPU and wall time per frame, the loops found, and the RSS.

    /usr/bin/python3 bench/loop/long_run.py --supervins build/bin/supervins --dataset loop30 \
        --config config/sim_mono_imu.yaml --mode mono --out build/bench-long-run

Writes OUT/samples.csv (every sample), OUT/minutes.csv (per sequence minute), OUT/summary.json
(the targets: RSS <= 1.5 GB at the end, CPU time per frame in the last minute within 10 % of
the first full minute after initialisation, loops found in the last five minutes), OUT/table.md
(the per-minute table of docs/benchmarks.md) and OUT/long_run.png (RSS and CPU ms per frame against the sequence minute). Exit 0 when the run
finished, whatever the targets say (they are measurements), 1 when it failed.
"""
import argparse
import json
import os
import re
import subprocess
import sys
import threading
import time

PROGRESS = re.compile(r"frames (\d+)/(\d+)\s+([0-9.]+) Hz")


def read_proc(pid):
    """(rss MiB, cpu seconds) of a running process, or None when it is gone."""
    try:
        with open(f"/proc/{pid}/status") as f:
            rss_kb = next(int(line.split()[1]) for line in f if line.startswith("VmRSS:"))
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        ticks = os.sysconf("SC_CLK_TCK")
        return rss_kb / 1024.0, (int(fields[11]) + int(fields[12])) / ticks
    except (OSError, StopIteration, IndexError, ValueError):
        return None


def load_average():
    with open("/proc/loadavg") as f:
        return float(f.read().split()[0])


def plot(path, minutes):
    """RSS [MiB] and CPU ms per frame against the sequence minute, with OpenCV (no matplotlib here)."""
    import cv2
    import numpy as np
    w, h, m = 900, 520, 70
    img = np.full((h, w, 3), 255, np.uint8)
    xs = [r["minute"] for r in minutes]
    series = [("RSS [MiB]", [r["rss_mib"] for r in minutes], (200, 60, 20)),
              ("CPU ms per frame", [r["cpu_ms_per_frame"] for r in minutes], (20, 20, 200))]
    if not xs:
        return
    x_max = max(xs) + 1
    panel_h = (h - 2 * m) // 2
    for k, (name, ys, colour) in enumerate(series):
        top = m + k * (panel_h + 20)
        valid = [y for y in ys if y is not None]
        y_max = max(valid) * 1.15 if valid and max(valid) > 0 else 1.0
        cv2.rectangle(img, (m, top), (w - 20, top + panel_h - 20), (0, 0, 0), 1)
        cv2.putText(img, f"{name} (max {y_max / 1.15:.1f})", (m + 5, top + 15), cv2.FONT_HERSHEY_SIMPLEX, 0.5, colour, 1)
        for frac in (0.0, 0.5, 1.0):
            y = top + panel_h - 20 - int(frac * (panel_h - 40))
            cv2.putText(img, f"{frac * y_max:.0f}", (5, y + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1)
        points = [(m + int((x + 0.5) / x_max * (w - 20 - m)), top + panel_h - 20 - int(y / y_max * (panel_h - 40)))
                  for x, y in zip(xs, ys) if y is not None]
        for a, b in zip(points, points[1:]):
            cv2.line(img, a, b, colour, 2)
        for p in points:
            cv2.circle(img, p, 3, colour, -1)
    for minute in range(0, int(x_max) + 1, 5):
        x = m + int(minute / x_max * (w - 20 - m))
        cv2.putText(img, str(minute), (x - 5, h - m + 15), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1)
    cv2.putText(img, "minute of the sequence", (w // 2 - 80, h - 25), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1)
    cv2.imwrite(path, img)


def write_table(path, minutes):
    """The per-minute table of docs/benchmarks.md ("A 30-minute looping run", a generated block):
    minutes 0, 1, 5, 10, ... and the last, and the means of the first and last five full minutes
    (minute 0 holds the initialisation)."""
    if not minutes:
        return
    last = minutes[-1]["minute"]
    wanted = sorted({0, 1, last} | set(range(5, last, 5)))
    rows = [r for r in minutes if r["minute"] in wanted]
    full = [r for r in minutes if r["minute"] >= 1]
    head, tail = full[:5], full[-5:]

    def mean(rs, key):
        return sum(r[key] for r in rs) / len(rs) if rs else float("nan")
    cols = [str(r["minute"]) for r in rows] + [f"mean {head[0]['minute']}-{head[-1]['minute']}" if head else "",
                                                f"mean {tail[0]['minute']}-{tail[-1]['minute']}" if tail else ""]
    lines = ["| minute of the sequence | " + " | ".join(cols) + " |", "|---" * (len(cols) + 1) + "|"]
    for name, key, fmt in (("RSS [MiB]", "rss_mib", "{:.0f}"),
                           ("CPU ms per frame (process, all threads)", "cpu_ms_per_frame", "{:.1f}"),
                           ("wall ms per frame", "wall_ms_per_frame", "{:.0f}"),
                           ("loops accepted in the minute", "loops", "{:.0f}"),
                           ("load average", "load", "{:.1f}")):
        values = [fmt.format(r[key]) for r in rows] + [fmt.format(mean(head, key)), fmt.format(mean(tail, key))]
        lines.append(f"| {name} | " + " | ".join(values) + " |")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--supervins", required=True)
    parser.add_argument("--dataset", required=True)
    parser.add_argument("--config", required=True)
    parser.add_argument("--mode", choices=["mono", "stereo"], default="mono")
    parser.add_argument("--frontend", default="klt")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--sample", type=float, default=5.0, help="seconds between samples")
    parser.add_argument("--camera-hz", type=float, default=20.0, help="camera rate (frames per sequence second)")
    parser.add_argument("extra", nargs="*", help="more `supervins run` options (after --)")
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    out = lambda name: os.path.join(args.out, name)  # noqa: E731
    command = [args.supervins, "run", "--dataset", args.dataset, "--config", args.config, f"--{args.mode}",
               "--frontend", args.frontend, "--out", out("vio.tum"), "--out-loop", out("loop.tum"),
               "--stats", out("stats.json"), "--progress", "2", "--max-lost-share", "1"] + args.extra
    print(" ".join(command), flush=True)
    log = open(out("run.log"), "w")
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1)
    frames = [0]

    def reader():
        for line in process.stdout:
            log.write(line)
            match = PROGRESS.search(line)
            if match:
                frames[0] = int(match.group(1))
        log.flush()

    thread = threading.Thread(target=reader, daemon=True)
    thread.start()
    start = time.monotonic()
    samples = []
    with open(out("samples.csv"), "w") as csv:
        csv.write("wall_s,frames,rss_mib,cpu_s,load\n")
        while process.poll() is None:
            sample = read_proc(process.pid)
            if sample is not None:
                row = (time.monotonic() - start, frames[0], sample[0], sample[1], load_average())
                samples.append(row)
                csv.write("%.1f,%d,%.1f,%.2f,%.2f\n" % row)
                csv.flush()
            time.sleep(args.sample)
    thread.join()
    log.close()
    code = process.returncode
    print(f"supervins run exited with {code} after {time.monotonic() - start:.0f} s", flush=True)

    # Per sequence minute: the samples whose frame count falls in it.
    per_minute = int(round(args.camera_hz * 60))
    loops_at = []
    events = out("loop.loops.csv")
    if os.path.isfile(events):
        with open(events) as f:
            header = f.readline().strip().split(",")  # kind,query_t,... (query_t in seconds)
            column = header.index("query_t")
            for line in f:
                if line.strip():
                    loops_at.append(round(float(line.split(",")[column]) * 1e9))
    t_first = None
    with open(os.path.join(args.dataset, "mav0", "cam0", "data.csv")) as f:
        for line in f:
            if line[0].isdigit():
                t_first = int(line.split(",")[0])
                break
    minutes = []
    for minute in range(0, max(1, (samples[-1][1] if samples else 0) // per_minute + 1)):
        inside = [s for s in samples if minute * per_minute <= s[1] < (minute + 1) * per_minute]
        if len(inside) < 2 or inside[-1][1] == inside[0][1]:
            continue
        df = inside[-1][1] - inside[0][1]
        loops = sum(1 for t in loops_at if t_first is not None and minute * 60e9 <= t - t_first < (minute + 1) * 60e9)
        minutes.append({"minute": minute, "frames": df,
                        "cpu_ms_per_frame": 1000.0 * (inside[-1][3] - inside[0][3]) / df,
                        "wall_ms_per_frame": 1000.0 * (inside[-1][0] - inside[0][0]) / df,
                        "rss_mib": inside[-1][2], "loops": loops,
                        "load": sum(s[4] for s in inside) / len(inside)})
    with open(out("minutes.csv"), "w") as f:
        f.write("minute,frames,cpu_ms_per_frame,wall_ms_per_frame,rss_mib,loops,load\n")
        for r in minutes:
            f.write("{minute},{frames},{cpu_ms_per_frame:.2f},{wall_ms_per_frame:.2f},{rss_mib:.1f},{loops},{load:.2f}\n"
                    .format(**r))
    summary = {"command": command, "exit_code": code, "minutes": len(minutes), "loops": len(loops_at),
               "peak_rss_mib": max((s[2] for s in samples), default=None)}
    if len(minutes) >= 3:
        first, last = minutes[1], minutes[-1]  # minute 0 holds the initialisation
        summary.update({"first_minute": first["minute"], "last_minute": last["minute"],
                        "cpu_ms_per_frame_first": first["cpu_ms_per_frame"],
                        "cpu_ms_per_frame_last": last["cpu_ms_per_frame"],
                        "cpu_time_ratio_last_to_first": last["cpu_ms_per_frame"] / first["cpu_ms_per_frame"],
                        "loops_last_5_minutes": sum(r["loops"] for r in minutes[-5:]),
                        "rss_mib_last": last["rss_mib"],
                        "targets": {"rss_le_1.5GB": last["rss_mib"] <= 1.5 * 1024,
                                    "time_within_10pct": last["cpu_ms_per_frame"] <= 1.1 * first["cpu_ms_per_frame"],
                                    "loops_still_found": sum(r["loops"] for r in minutes[-5:]) > 0}})
    if os.path.isfile(out("stats.json")):
        with open(out("stats.json")) as f:
            stats = json.load(f)
        summary["processed_hz"] = stats.get("processed_hz")
        summary["skipped"] = stats.get("skipped")
        summary["failures"] = stats.get("failures")
        summary["loop"] = stats.get("loop")
    with open(out("summary.json"), "w") as f:
        json.dump(summary, f, indent=2)
    write_table(out("table.md"), minutes)
    plot(out("long_run.png"), minutes)
    print(json.dumps({k: v for k, v in summary.items() if k != "command"}, indent=2))
    return 0 if code == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
