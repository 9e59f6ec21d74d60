#!/usr/bin/python3
"""Runs the libFuzzer targets of fuzz/ (issue 17; `make fuzz`).

For each target: builds a seed corpus from the project's own files and ../shared (trajectories,
EuRoC CSVs and sensor.yaml files, VINS configs and calibrations, a small safetensors file, the
magic headers of vocabularies and maps), each seed prefixed with the byte that selects the
parser inside the target and cut to --max-len bytes at a line end; then runs the target until
--runs executions or --seconds, whichever first. Reports executions, executions per second,
crashes (any finding: sanitizer report, uncaught exception of another kind, timeout, out of
memory; the reproducer is kept in --out/<target>/) as a Markdown table and JSON.

  /usr/bin/python3 bench/run_fuzz.py --build build-fuzz --out build-fuzz/fuzz-results
"""

import argparse
import glob
import json
import os
import re
import shutil
import struct
import subprocess
import sys
import time
import zlib

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED = os.path.join(os.path.dirname(REPO), "shared")


def head(path, max_len):
    with open(path, "rb") as f:
        data = f.read(max_len)
    if len(data) == max_len and b"\n" in data:
        data = data[: data.rindex(b"\n") + 1]
    return data


def files(pattern):
    return sorted(glob.glob(pattern, recursive=True))


def tiny_safetensors():
    header = json.dumps({"__metadata__": {"format": "pt"},
                         "a": {"dtype": "F32", "shape": [2, 2], "data_offsets": [0, 16]},
                         "b": {"dtype": "I64", "shape": [1], "data_offsets": [16, 24]}}).encode()
    header += b" " * ((8 - len(header) % 8) % 8)
    return struct.pack("<Q", len(header)) + header + struct.pack("<4f", 1, 2, 3, 4) + struct.pack("<q", 7)


def tiny_map_v2():
    """A valid version-2 map (loop/map_file.cpp): one keyframe of two 4-d int8 descriptors."""
    n, dim = 2, 4
    identity = struct.pack("<12d", 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0)
    name = b"synthetic"
    body = struct.pack("<I", 2) + struct.pack("<I", len(name)) + name + struct.pack("<iIiQ", dim, 0, 2, 1)
    body += struct.pack("<q", 1_000_000_000) + identity + struct.pack("<iiI", 752, 480, n)
    body += struct.pack("<4f", 10, 20, 30, 40) + struct.pack("<4d", 0.1, 0.2, 0.3, 0.4)
    body += struct.pack("<B", 1) + struct.pack("<8b", 127, -3, 5, 0, -127, 1, 2, 3) + struct.pack("<2f", 0.01, 0.02)
    body += struct.pack("<6f", 0, 0, 1, 0, 0, 2)
    body += struct.pack("<II", 0, 0) + struct.pack("<I", 0) + struct.pack("<2I", 0, 0)
    body += identity + struct.pack("<3d", 0, 0, 0) + struct.pack("<d", 0.0) + struct.pack("<Q", 0)
    return b"SVINSMAP" + body + struct.pack("<I", zlib.crc32(body))


def seeds(max_len):
    """{target: [(selector, bytes)]}"""
    real = os.path.join(SHARED, "data", "real")
    out = {t: [] for t in ("fuzz_trajectory", "fuzz_euroc_dataset", "fuzz_yaml_configs", "fuzz_binary_files")}
    # Trajectories: TUM and KITTI files of evo's test data, EuRoC ground truths.
    for p in files(os.path.join(real, "evo_test_data", "**", "*")):
        if os.path.isfile(p) and ("tum" in p.lower() or p.endswith(".txt")):
            out["fuzz_trajectory"].append((0 if "kitti" not in p.lower() else 4, head(p, max_len)))
            out["fuzz_trajectory"].append((1, head(p, max_len)))
    for p in files(os.path.join(real, "openvins_euroc_groundtruth", "*.csv"))[:3]:
        out["fuzz_trajectory"] += [(2, head(p, max_len)), (3, head(p, max_len))]
    out["fuzz_trajectory"].append((5, b"# t_ns,status,x,y,z,qx,qy,qz,qw\n1000,tracking,0,0,0,0,0,0,1\n2000,lost,1,0,0,0,0,0,1\n"))
    for p in files(os.path.join(REPO, "build", "**", "cam0", "exposure.csv"))[:1]:
        out["fuzz_trajectory"].append((6, head(p, max_len)))
    # The EuRoC folder's files, from the real clips.
    for clip in ("kimera_micro_euroc_V1_01", "euroc_MH05_clip_10s"):
        mav0 = os.path.join(real, clip, "mav0")
        for i, rel in enumerate(["cam0/data.csv", "cam1/data.csv", "imu0/data.csv",
                                 "state_groundtruth_estimate0/data.csv", "cam0/sensor.yaml", "imu0/sensor.yaml"]):
            p = os.path.join(mav0, rel)
            if os.path.exists(p):
                out["fuzz_euroc_dataset"].append((i, head(p, max_len)))
    # YAML: sensor.yaml files, the shipped calibrations and configs (calibration names pointed at
    # the target's fixed cam0.yaml).
    for p in files(os.path.join(real, "*", "mav0", "cam0", "sensor.yaml")):
        out["fuzz_yaml_configs"].append((0, head(p, max_len)))
    for p in files(os.path.join(real, "*", "mav0", "imu0", "sensor.yaml")):
        out["fuzz_yaml_configs"].append((1, head(p, max_len)))
    for p in files(os.path.join(REPO, "config", "*.yaml")):
        text = head(p, max_len)
        if b"projection_parameters" in text:
            out["fuzz_yaml_configs"].append((2, text))
        else:
            text = re.sub(rb'(cam[01]_calib:\s*)"?[^"\n]+"?', rb'\1"cam0.yaml"', text)
            out["fuzz_yaml_configs"].append((3, text))
    # Binary files.
    out["fuzz_binary_files"] += [(0, tiny_safetensors()), (1, b"SVINSVOC\x01\x00\x00\x00"),
                                 (2, b"supervins-vocabulary 1\n"), (3, b"SVINSMAP\x01\x00\x00\x00"),
                                 (3, tiny_map_v2())]
    return out


def run_target(binary, corpus, artifacts, runs, seconds, max_len, log_path):
    cmd = [binary, corpus, f"-runs={runs}", f"-max_total_time={seconds}", f"-max_len={max_len}",
           "-timeout=10", "-rss_limit_mb=2048", "-print_final_stats=1", f"-artifact_prefix={artifacts}/"]
    start = time.time()
    with open(log_path, "w") as log:
        p = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT)
    wall = time.time() - start
    text = open(log_path, errors="replace").read()
    m = re.search(r"stat::number_of_executed_units:\s*(\d+)", text)
    execs = int(m.group(1)) if m else None
    crashes = sorted(f for f in os.listdir(artifacts) if re.match(r"(crash|leak|timeout|oom)-", f))
    return {"exit_code": p.returncode, "executions": execs, "wall_s": wall,
            "execs_per_s": execs / wall if execs and wall > 0 else None, "findings": crashes}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build-fuzz")
    ap.add_argument("--out", default="build-fuzz/fuzz-results")
    ap.add_argument("--runs", type=int, default=1_000_000)
    ap.add_argument("--seconds", type=int, default=600, help="per target, at most")
    ap.add_argument("--max-len", type=int, default=4096)
    ap.add_argument("--targets", default="")
    ap.add_argument("--json")
    ap.add_argument("--markdown")
    args = ap.parse_args()
    all_seeds = seeds(args.max_len)
    targets = args.targets.split(",") if args.targets else list(all_seeds)
    results = {}
    for target in targets:
        binary = os.path.join(args.build, "fuzz", target)
        if not os.path.exists(binary):
            sys.exit(f"{binary} is missing: build it with `make fuzz` (clang-14, SUPERVINS_FUZZ=ON)")
        corpus = os.path.join(args.out, target, "corpus")
        artifacts = os.path.join(args.out, target, "findings")
        shutil.rmtree(os.path.join(args.out, target), ignore_errors=True)
        os.makedirs(corpus)
        os.makedirs(artifacts)
        for i, (selector, data) in enumerate(all_seeds[target]):
            with open(os.path.join(corpus, f"seed{i:03d}"), "wb") as f:
                f.write(bytes([selector]) + data)
        r = run_target(binary, corpus, artifacts, args.runs, args.seconds, args.max_len,
                       os.path.join(args.out, target, "fuzz.log"))
        r["seeds"] = len(all_seeds[target])
        results[target] = r
        print(f"{target}: {r['executions']} executions in {r['wall_s']:.0f} s, findings {r['findings']}",
              file=sys.stderr, flush=True)
    lines = ["| target | parsers | seeds | executions | exec/s | findings |", "|---|---|---|---|---|---|"]
    parsers = {"fuzz_trajectory": "TUM, EuRoC states/poses, KITTI, format detection, pose status, exposure CSV",
               "fuzz_euroc_dataset": "EuRoC folder: cam0/cam1 lists, IMU, ground truth, sensor.yaml",
               "fuzz_yaml_configs": "sensor.yaml (camera, IMU), VINS camera calibration, VINS/SuperVINS config",
               "fuzz_binary_files": "safetensors, vocabulary (binary, text), loop map"}
    for t, r in results.items():
        lines.append(f"| {t} | {parsers.get(t, '')} | {r['seeds']} | {r['executions']} | "
                     f"{r['execs_per_s']:.0f} | {len(r['findings'])} |" if r["execs_per_s"] else
                     f"| {t} | {parsers.get(t, '')} | {r['seeds']} | {r['executions']} | - | {len(r['findings'])} |")
    table = "\n".join(lines) + "\n"
    print(table)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(table)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)
    if any(r["findings"] or (r["executions"] or 0) < args.runs for r in results.values()):
        sys.exit("fuzzing found something (see the findings folders) or ran fewer executions than --runs")


if __name__ == "__main__":
    main()
