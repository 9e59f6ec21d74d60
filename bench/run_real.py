#!/usr/bin/python3
"""Real MH_05 images as the ruler (issue 15, item 4; docs/benchmarks.md, "Real MH_05 images").

    /usr/bin/python3 bench/run_real.py --supervins build/bin/supervins --out build/bench-real
        [--clip ../shared/data/real/euroc_MH05_clip_10s] [--frontends auto] [--stride 5] [--runs 3]
        [--markdown build/bench-real/table.md] [--rerun] [--table-only]

(a) The frame-pair ruler: `supervins pair-ruler` for every front end (klt, superpoint, hybrid, and
    xfeat when ../shared/weights/xfeat_lightglue_onnx converts) at gaps 1, 2, 5, 10, 20, start frames
    every --stride frames, into OUT/ruler/<frontend>.json.
(b) The semi-real sequence: `supervins add-imu` writes OUT/semi_real_MH05 (the real images, a SYNTHETIC
    IMU from the ground truth), then `supervins run --mono` with each front end's EuRoC config, --runs
    runs each, ATE (posyaw, se3) and the tracking status, into OUT/semi_real/<frontend>/mono/.
Resumable: a ruler JSON or a run whose result JSON is complete is not run again (--rerun: all
again). The tables go to stdout, --markdown, and OUT/results.json; each table also alone to
OUT/ruler.md and OUT/semi_real.md (docs/benchmarks.md's generated blocks, `make bench-tables`).
"""

import argparse
import json
import os
import platform
import re
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import run_klt_suite as klt  # noqa: E402
import run_suite as suite  # noqa: E402  (configs, xfeat weights, one run + eval)

REPO = klt.REPO
GAPS = (1, 2, 5, 10, 20)
SEMI = "semi_real_MH05"


def cpu_has_bf16():
    try:
        with open("/proc/cpuinfo") as fh:
            return "avx512_bf16" in fh.read()
    except OSError:
        return False


def fp32_config(args, config):
    """The config with nn_precision: fp32 (for CPUs without AVX512-BF16, where the shipped bf16 fails in
    oneDNN), written into OUT/configs with its relative paths made absolute."""
    with open(config) as fh:
        text = fh.read()
    if not re.search(r"^nn_precision:\s*bf16", text, flags=re.M):
        return config
    text = re.sub(r"^nn_precision:\s*bf16", "nn_precision: fp32", text, flags=re.M)
    text = text.replace('"euroc_cam', '"' + os.path.join(REPO, "config", "euroc_cam"))
    text = text.replace('"../models/', '"' + os.path.join(REPO, "models") + "/")
    out = os.path.join(args.out, "configs", os.path.basename(config).replace(".yaml", "_fp32.yaml"))
    os.makedirs(os.path.dirname(out), exist_ok=True)
    with open(out, "w") as fh:
        fh.write(text)
    return out


def frontends_and_configs(args):
    """{frontend: config path or None}, and {frontend: why it is missing}."""
    wanted = ["klt", "superpoint", "hybrid", "xfeat"] if args.frontends == "auto" else args.frontends.split(",")
    configs, missing = {}, {}
    for fe in wanted:
        if fe not in suite.FRONTENDS:
            sys.exit(f"--frontends: unknown front end '{fe}' ({', '.join(suite.FRONTENDS)})")
        try:
            configs[fe] = suite.config_for(args, fe, "mono", True)
            if not args.bf16:
                configs[fe] = fp32_config(args, configs[fe])
        except (SystemExit, subprocess.CalledProcessError) as e:
            missing[fe] = f"cannot load: {e}"
            print(f"{fe}: {missing[fe]}", file=sys.stderr)
    return configs, missing


def run_ruler(args, fe, config):
    out = os.path.join(args.out, "ruler", f"{fe}.json")
    if not args.rerun and os.path.exists(out):
        return out
    os.makedirs(os.path.dirname(out), exist_ok=True)
    cmd = [args.supervins, "pair-ruler", "--dataset", args.clip, "--config", config, "--frontend", fe, "--stride",
           str(args.stride), "--gaps", ",".join(str(g) for g in GAPS), "--json", out]
    start = time.time()
    rc = klt.run(cmd, os.path.join(args.out, "ruler", f"{fe}.log"))
    print(f"ruler {fe}: exit {rc}, {time.time() - start:.0f} s", file=sys.stderr, flush=True)
    return out if rc == 0 else None


def make_semi_real(args):
    dst = os.path.join(args.out, SEMI)
    if not args.rerun and os.path.exists(os.path.join(dst, "mav0", "cam0", "data.csv")):
        return dst
    cmd = [args.supervins, "add-imu", "--dataset", args.clip, "--out", dst, "--overwrite"]
    rc = klt.run(cmd, os.path.join(args.out, "add-imu.log"))
    if rc != 0:
        sys.exit(f"add-imu failed (exit {rc}); see {os.path.join(args.out, 'add-imu.log')}")
    return dst


def f(v, spec=".3f"):
    return klt.fmt(v, spec)


def ruler_table(rulers, missing):
    lines = ["| gap | front end | pairs | rot. err. median [deg] | transl. dir. err. median [deg] | survival median "
             "| precision median (1 px) | features at i median | correspondences median | pose failures | ms/frame |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for gap in GAPS:
        for fe, r in rulers.items():
            row = next((g for g in r["gaps"] if g["gap"] == gap), None) if r else None
            if row is None:
                continue
            lines.append(f"| {gap} | {fe} | {row['pairs']} | {f(row['median_rotation_error_deg'])} | "
                         f"{f(row['median_translation_error_deg'], '.2f')} | {f(row['median_survival'])} | "
                         f"{f(row['median_precision'])} | {f(row['median_features_a'], '.0f')} | "
                         f"{f(row['median_correspondences'], '.0f')} | "
                         f"{row['pose_failures']} | {f(r.get('tracker_ms_per_frame'), '.0f')} |")
    for fe, why in missing.items():
        lines.append(f"| all | {fe} | — | {why} | | | | | | | |")
    return "\n".join(lines)


def semi_table(cells, missing, runs):
    lines = ["| front end | runs ok | ATE posyaw median [m] (runs) | vs KLT | ATE SE3 median [m] | failures | "
             "front-end losses | final status | Hz |",
             "|---|---|---|---|---|---|---|---|---|"]
    base = cells.get("klt", {}).get("ate_posyaw_m")
    for fe, s in cells.items():
        vs = "—" if fe == "klt" or not base or s["ate_posyaw_m"] is None else f"{s['ate_posyaw_m'] / base:.2f}x"
        each = ", ".join(f(a) for a in s["ate_each"])
        lines.append(f"| {fe} | {s['completed']}/{runs} | {f(s['ate_posyaw_m'])} ({each}) | {vs} | {f(s['ate_se3_m'])} "
                     f"| {s['failures']} | {s['frontend_losses']} | {', '.join(s['final_status'])} | "
                     f"{f(s['hz'], '.1f')} |")
    for fe, why in missing.items():
        lines.append(f"| {fe} | — | {why} | | | | | | |")
    return "\n".join(lines)


def verdicts(rulers, cells, runs):
    """Issue 15's real-image targets for every learned front end, one line each."""
    lines = []
    klt_r = rulers.get("klt")
    klt_s = cells.get("klt")
    for fe in list(rulers) + [c for c in cells if c not in rulers]:
        if fe == "klt":
            continue
        parts = []
        r = rulers.get(fe)
        if r and klt_r:
            by_gap = {g["gap"]: g for g in r["gaps"]}
            base = {g["gap"]: g for g in klt_r["gaps"]}
            rot = [g for g in GAPS if g in by_gap and by_gap[g]["median_rotation_error_deg"] is not None and
                   by_gap[g]["median_rotation_error_deg"] <= base[g]["median_rotation_error_deg"]]
            surv = [g for g in GAPS if g in by_gap and by_gap[g]["median_survival"] >= base[g]["median_survival"]]
            parts.append(f"rotation error <= KLT's at gaps {rot or 'none'} of {list(GAPS)}")
            parts.append(f"survival >= KLT's at gaps {surv or 'none'}")
        s = cells.get(fe)
        if s and klt_s and s["ate_posyaw_m"] is not None and klt_s["ate_posyaw_m"]:
            ratio = s["ate_posyaw_m"] / klt_s["ate_posyaw_m"]
            lost = s["failures"] > 0 or not s["final_tracking"] or s["completed"] < runs
            parts.append(f"semi-real ATE {ratio:.2f}x KLT's (target <= 0.8x), "
                         f"{'lost tracking or failed in some run' if lost else 'never lost tracking'}")
        lines.append(f"- {fe}: " + "; ".join(parts))
    return "\n".join(lines)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--supervins", default=os.path.join(REPO, "build", "bin", "supervins"))
    p.add_argument("--clip", default=os.path.join(REPO, "..", "shared", "data", "real", "euroc_MH05_clip_10s"))
    p.add_argument("--out", required=True)
    p.add_argument("--frontends", default="auto", help="comma-separated; auto = klt, superpoint, hybrid, xfeat")
    p.add_argument("--stride", type=int, default=5, help="ruler start frames every this many frames")
    p.add_argument("--runs", type=int, default=3, help="semi-real runs per front end")
    p.add_argument("--shared-weights", default=os.path.join(REPO, "..", "shared", "weights", "xfeat_lightglue_onnx"))
    p.add_argument("--markdown")
    p.add_argument("--rerun", action="store_true")
    p.add_argument("--table-only", action="store_true", help="run nothing; the tables from the results present")
    p.add_argument("--bf16", choices=("auto", "yes", "no"), default="auto",
                   help="keep the configs' nn_precision: bf16 (auto: when the CPU has AVX512-BF16)")
    p.add_argument("--skip-ruler", action="store_true")
    p.add_argument("--skip-semi", action="store_true")
    args = p.parse_args()
    if not os.path.isdir(args.clip):
        sys.exit(f"{args.clip} is absent (../shared/data/real/euroc_MH05_clip_10s)")
    args.out = os.path.abspath(args.out)  # the configs written there name files there
    os.makedirs(args.out, exist_ok=True)
    args.clip = os.path.abspath(args.clip)
    args.bf16 = cpu_has_bf16() if args.bf16 == "auto" else args.bf16 == "yes"
    if not args.bf16:
        print("nn_precision: fp32 (this CPU has no AVX512-BF16)", file=sys.stderr)
    configs, missing = frontends_and_configs(args)

    rulers = {}
    if not args.skip_ruler:
        for fe, config in configs.items():
            path = os.path.join(args.out, "ruler", f"{fe}.json") if args.table_only else run_ruler(args, fe, config)
            try:
                with open(path) as fh:
                    rulers[fe] = json.load(fh)
            except (OSError, TypeError, ValueError):
                rulers[fe] = None
                missing.setdefault(fe, "ruler failed (see OUT/ruler/<frontend>.log)")

    cells = {}
    if not args.skip_semi:
        dataset = os.path.join(args.out, SEMI) if args.table_only else make_semi_real(args)
        gt = os.path.join(dataset, "mav0", "state_groundtruth_estimate0", "data.csv")
        for fe, config in configs.items():
            out_dir = os.path.join(args.out, "semi_real", fe, "mono")
            runs = []
            for k in range(args.runs):
                tag = f"run{k + 1}"
                r = suite.load_complete(suite.result_path(out_dir, tag))
                if (r is None or args.rerun) and not args.table_only:
                    r = suite.one_run(args, dataset, gt, fe, "mono", config, out_dir, tag)
                    print(f"semi-real {fe} {tag}: exit {r['exit_code']}, ATE posyaw {f(r.get('ate_posyaw'))} m, "
                          f"{r['wall_s']:.0f} s", file=sys.stderr, flush=True)
                if r is not None:
                    runs.append(r)
            s = klt.summarise(SEMI, "real", 9.95, "mono", runs, None)
            s["ate_each"] = [r.get("ate_posyaw") for r in runs]
            s["final_status"] = [r.get("stats", {}).get("final_status", f"exit {r['exit_code']}") for r in runs]
            cells[fe] = s

    commit = subprocess.run(["git", "-C", REPO, "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True).stdout.strip()
    command = " ".join(["/usr/bin/python3", "bench/run_real.py"] + sys.argv[1:])
    text = ("### Frame-pair ruler\n\n" + ruler_table(rulers, missing) + "\n\n### Semi-real mono + synthetic IMU\n\n" +
            semi_table(cells, missing, args.runs) + "\n\n### Targets (issue 15)\n\n" +
            verdicts(rulers, cells, args.runs) +
            f"\n\nCommand: `{command}`, commit {commit}, {platform.node()}, nn_precision "
            f"{'bf16' if args.bf16 else 'fp32'}, load average "
            f"{os.getloadavg()[0]:.1f} at the end\n")
    print(text)
    # Each table also on its own, for docs/benchmarks.md's generated blocks (make bench-tables).
    for name, table in (("ruler.md", ruler_table(rulers, missing)),
                        ("semi_real.md", semi_table(cells, missing, args.runs))):
        with open(os.path.join(args.out, name), "w") as fh:
            fh.write(table + "\n")
    if args.markdown:
        with open(args.markdown, "w") as fh:
            fh.write(text)
    suite.write_json_atomically(os.path.join(args.out, "results.json"),
                                {"commit": commit, "command": command, "missing": missing,
                                 "ruler": {fe: (r["gaps"] if r else None) for fe, r in rulers.items()},
                                 "semi_real": cells})


if __name__ == "__main__":
    main()
