#!/usr/bin/python3
"""Loop-detection benchmark with ground truth (issue 20): does loop closure find the revisits a
flight really makes, and does it never accept a false one?

For each simulated flight on a real EuRoC motion (generated with `supervins sim` into --sequences,
or given with --sequence NAME=DIR) and each mode, runs `supervins run` with loop closure and
`--loop-queries` (every loop keyframe's database query: its best place, normalised score and
outcome), then scores it against the simulator's exact ground truth:

* Ground-truth revisit pairs: two loop keyframes (the ones the pose graph keeps) at least
  EXCLUDE_RECENT_S apart whose bodies are within REVISIT_DISTANCE_M and REVISIT_ANGLE_DEG (the
  full rotation angle between the two body orientations), and, when the sequence has the
  simulator's depth (`sim --depth`), whose views overlap: at least MIN_OVERLAP of a 16x10 grid of
  the query's cam0 pixels with a depth land inside the old keyframe's cam0 image at a depth that
  agrees with its depth image (within 10 %, i.e. not occluded).
* Places: the queries that have a ground-truth revisit, in time order, grouped greedily: a query
  joins the current place when it comes within PLACE_GAP_S of the place's previous query and
  within PLACE_SIZE_M of its first query; otherwise it starts a new place. A place is recalled
  when an accepted loop whose query lies in it is correct.
* Accepted loops: correct when the loop's relative pose T_candidate_query (from PnP) agrees with
  the ground truth's within LOOP_MAX_ERROR_M and LOOP_MAX_ERROR_DEG (a loop with a wrong relative
  pose is a false loop, however close the two places are). Precision = correct / accepted.
* Precision-recall curve of the candidate scores: every query with a best place (the winning
  island's best keyframe), scored by its normalised score (score / score against the previous
  keyframe, as DBoW2), is a true positive when its best place is a ground-truth revisit pair.
  Recall = true positives above the threshold / queries with a ground-truth revisit.

Also: keyframes skipped (extraction behind), time per keyframe, ATE of the VIO and of the
loop-corrected trajectory (`supervins eval`, posyaw).

Writes a Markdown table (stdout and --markdown), every number as JSON (--json) and the PR curves
as a PNG (--png, drawn with OpenCV). Run it with Debian's interpreter:

  /usr/bin/python3 bench/loop_recall.py --supervins build/bin/supervins --out build/bench-loop-recall
"""

import argparse
import csv
import json
import math
import os
import re
import subprocess
import sys
import time

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GT_DIR = "/work/shared/data/real/openvins_euroc_groundtruth"

EXCLUDE_RECENT_S = 20.0  # LoopClosureConfig::exclude_recent_s: younger keyframes are never candidates
REVISIT_DISTANCE_M = 0.5
REVISIT_ANGLE_DEG = 20.0
MIN_OVERLAP = 0.3
PLACE_GAP_S = 2.0
PLACE_SIZE_M = 1.0
LOOP_MAX_ERROR_M = 0.25
LOOP_MAX_ERROR_DEG = 5.0

# name, trajectory file (in GT_DIR), preset, duration [s], seed
SMALL = [
    ("V101_normal_90", "V1_01_easy_original.txt", "normal", 90.0, 1),
]
FULL = SMALL + [
    ("V101_dark_90", "V1_01_easy_original.txt", "dark", 90.0, 1),
    ("V102_normal_80", "V1_02_medium.csv", "normal", 80.0, 2),
    ("V102_blur_80", "V1_02_medium.csv", "blur", 80.0, 2),
    ("V201_normal_100", "V2_01_easy.csv", "normal", 100.0, 3),
    ("V201_dark_100", "V2_01_easy.csv", "dark", 100.0, 3),
    ("MH01_normal_120", "MH_01_easy.txt", "normal", 120.0, 4),
]


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def run(cmd, log_path):
    with open(log_path, "w") as f:
        f.write(" ".join(cmd) + "\n")
        f.flush()
        return subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT).returncode


# ---------------------------------------------------------------- geometry

def quat_to_R(qw, qx, qy, qz):
    n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    qw, qx, qy, qz = qw / n, qx / n, qy / n, qz / n
    return np.array([
        [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)],
        [2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)],
        [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)]])


def rot_angle_deg(R):
    c = (np.trace(R) - 1.0) / 2.0
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def load_gt(path):
    """EuRoC ground truth: times [ns] (int array), positions (N,3), rotations (N,3,3)."""
    t, p, R = [], [], []
    with open(path) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            v = line.split(",")
            t.append(int(v[0]))
            p.append([float(v[1]), float(v[2]), float(v[3])])
            R.append(quat_to_R(float(v[4]), float(v[5]), float(v[6]), float(v[7])))
    return np.array(t, dtype=np.int64), np.array(p), np.array(R)


def gt_pose(gt, t_ns):
    """Nearest ground-truth pose (the simulator writes it at 200 Hz; camera stamps are on it)."""
    ts, ps, Rs = gt
    i = int(np.searchsorted(ts, t_ns))
    if i >= len(ts) or (i > 0 and abs(ts[i - 1] - t_ns) < abs(ts[i] - t_ns)):
        i -= 1
    return ps[i], Rs[i]


def read_sensor_yaml(path):
    """cam0's T_BS, intrinsics, radtan distortion and resolution (the simulator's sensor.yaml)."""
    text = open(path).read()
    def numbers(key):
        m = re.search(key + r"\s*:\s*\[([^\]]*)\]", text, re.S)
        if not m:
            sys.exit(f"{path}: no '{key}'")
        return [float(x) for x in m.group(1).replace("\n", " ").split(",") if x.strip()]
    data_m = re.search(r"T_BS:.*?data:\s*\[([^\]]*)\]", text, re.S)
    if not data_m:
        sys.exit(f"{path}: no T_BS data")
    T = np.array([float(x) for x in data_m.group(1).replace("\n", " ").split(",") if x.strip()]).reshape(4, 4)
    return {"T_BS": T, "K": numbers("intrinsics"), "D": numbers("distortion_coefficients"),
            "size": [int(x) for x in numbers("resolution")]}


class Camera:
    def __init__(self, sensor):
        self.fx, self.fy, self.cx, self.cy = sensor["K"]
        self.k1, self.k2, self.p1, self.p2 = (sensor["D"] + [0, 0, 0, 0])[:4]
        self.w, self.h = sensor["size"]
        self.T_BS = sensor["T_BS"]

    def distort(self, x, y):
        r2 = x * x + y * y
        radial = 1 + self.k1 * r2 + self.k2 * r2 * r2
        xd = x * radial + 2 * self.p1 * x * y + self.p2 * (r2 + 2 * x * x)
        yd = y * radial + self.p1 * (r2 + 2 * y * y) + 2 * self.p2 * x * y
        return xd, yd

    def project(self, P):
        """P: (N,3) in the camera frame -> pixels (N,2), valid mask."""
        z = P[:, 2]
        ok = z > 1e-3
        zs = np.where(ok, z, 1.0)
        xd, yd = self.distort(P[:, 0] / zs, P[:, 1] / zs)
        u = self.fx * xd + self.cx
        v = self.fy * yd + self.cy
        ok &= (u >= 0) & (u <= self.w - 1) & (v >= 0) & (v <= self.h - 1)
        return np.stack([u, v], axis=1), ok

    def unproject(self, uv):
        """Pixels (N,2) -> normalised-plane rays (N,3) with z = 1 (iterative undistortion)."""
        xd = (uv[:, 0] - self.cx) / self.fx
        yd = (uv[:, 1] - self.cy) / self.fy
        x, y = xd.copy(), yd.copy()
        for _ in range(20):
            dx, dy = self.distort(x, y)
            x, y = x - (dx - xd), y - (dy - yd)
        return np.stack([x, y, np.ones_like(x)], axis=1)


class DepthOverlap:
    """View overlap of two cam0 images from the simulator's depth output (sim --depth)."""

    def __init__(self, seq_dir):
        self.dir = os.path.join(seq_dir, "mav0", "cam0", "depth")
        self.available = os.path.exists(os.path.join(self.dir, "data.csv"))
        if not self.available:
            return
        import cv2  # Debian's python3-opencv
        self.cv2 = cv2
        self.cam = Camera(read_sensor_yaml(os.path.join(seq_dir, "mav0", "cam0", "sensor.yaml")))
        self.poses = {}
        with open(os.path.join(self.dir, "data.csv")) as f:
            for line in f:
                if line.startswith("#") or not line.strip():
                    continue
                v = line.strip().split(",")
                T = np.eye(4)
                T[:3, :3] = quat_to_R(*[float(x) for x in v[5:9]])
                T[:3, 3] = [float(x) for x in v[2:5]]
                self.poses[int(v[0])] = (v[1], T)
        us, vs = np.meshgrid(np.linspace(20, self.cam.w - 21, 16), np.linspace(20, self.cam.h - 21, 10))
        self.grid = np.stack([us.ravel(), vs.ravel()], axis=1)
        self.rays = self.cam.unproject(self.grid)
        self.cache = {}

    def depth(self, t):
        if t not in self.cache:
            name, _ = self.poses[t]
            img = self.cv2.imread(os.path.join(self.dir, "data", name), self.cv2.IMREAD_UNCHANGED)
            if img is None:
                sys.exit(f"{os.path.join(self.dir, 'data', name)}: cannot read the depth image")
            self.cache[t] = img.astype(np.float64) / 1000.0
        return self.cache[t]

    def overlap(self, t_a, t_b):
        """Share of a's grid pixels with a depth that b sees, unoccluded."""
        if t_a not in self.poses or t_b not in self.poses:
            return None
        da = self.depth(t_a)
        z = da[self.grid[:, 1].round().astype(int), self.grid[:, 0].round().astype(int)]
        valid = z > 0
        if not valid.any():
            return 0.0
        P_a = self.rays[valid] * z[valid, None]
        T_wa, T_wb = self.poses[t_a][1], self.poses[t_b][1]
        T_ba = np.linalg.inv(T_wb) @ T_wa
        P_b = P_a @ T_ba[:3, :3].T + T_ba[:3, 3]
        uv, ok = self.cam.project(P_b)
        if not ok.any():
            return 0.0
        db = self.depth(t_b)
        zb = db[uv[ok, 1].round().astype(int), uv[ok, 0].round().astype(int)]
        agree = (zb > 0) & (np.abs(zb - P_b[ok, 2]) <= 0.1 * P_b[ok, 2])
        return float(agree.sum()) / float(valid.sum())


# ---------------------------------------------------------------- scoring

def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def seconds_to_ns(text):
    whole, _, frac = text.partition(".")
    return int(whole) * 1_000_000_000 + int((frac + "000000000")[:9])


def score_run(queries_csv, events_csv, gt, overlap):
    queries = read_csv(queries_csv)
    events = read_csv(events_csv) if os.path.exists(events_csv) else []
    kf_t = [seconds_to_ns(q["query_t"]) for q in queries]
    kf_pose = [gt_pose(gt, t) for t in kf_t]
    n = len(queries)
    pair_cache = {}

    def revisit(i, j):
        """Whether keyframes i (query) and j (older) are a ground-truth revisit pair."""
        key = (i, j)
        if key in pair_cache:
            return pair_cache[key]
        (p_i, R_i), (p_j, R_j) = kf_pose[i], kf_pose[j]
        ok = np.linalg.norm(p_i - p_j) <= REVISIT_DISTANCE_M and rot_angle_deg(R_j.T @ R_i) <= REVISIT_ANGLE_DEG
        if ok and overlap.available:
            o = overlap.overlap(kf_t[i], kf_t[j])
            ok = o is not None and o >= MIN_OVERLAP
        pair_cache[key] = ok
        return ok

    # Queries with a ground-truth revisit among the keyframes old enough to be candidates.
    positions = np.array([p for p, _ in kf_pose]) if n else np.zeros((0, 3))
    has_revisit = [False] * n
    pairs = 0
    for i in range(n):
        limit = kf_t[i] - int(EXCLUDE_RECENT_S * 1e9)
        old = [j for j in range(i) if kf_t[j] <= limit]
        if not old:
            continue
        d = np.linalg.norm(positions[old] - positions[i], axis=1)
        for j, dist in zip(old, d):
            if dist <= REVISIT_DISTANCE_M and revisit(i, j):
                has_revisit[i] = True
                pairs += 1

    # Places: greedy grouping of the revisiting queries in time.
    place_of = [-1] * n
    places = []  # (first query, last query)
    for i in range(n):
        if not has_revisit[i]:
            continue
        if places:
            first, last = places[-1]
            if (kf_t[i] - kf_t[last]) <= PLACE_GAP_S * 1e9 and np.linalg.norm(positions[i] - positions[first]) <= PLACE_SIZE_M:
                places[-1] = (first, i)
                place_of[i] = len(places) - 1
                continue
        places.append((i, i))
        place_of[i] = len(places) - 1

    # Accepted loops against the ground truth's relative pose.
    index_of_t = {t: k for k, t in enumerate(kf_t)}
    loops = []
    recalled = set()
    for e in events:
        if e["kind"] != "loop":
            continue
        tq, tc = seconds_to_ns(e["query_t"]), seconds_to_ns(e["candidate_t"])
        (p_q, R_q), (p_c, R_c) = gt_pose(gt, tq), gt_pose(gt, tc)
        R_gt = R_c.T @ R_q
        t_gt = R_c.T @ (p_q - p_c)
        R_est = quat_to_R(float(e["qw"]), float(e["qx"]), float(e["qy"]), float(e["qz"]))
        t_est = np.array([float(e["x"]), float(e["y"]), float(e["z"])])
        err_m = float(np.linalg.norm(t_est - t_gt))
        err_deg = rot_angle_deg(R_gt.T @ R_est)
        correct = err_m <= LOOP_MAX_ERROR_M and err_deg <= LOOP_MAX_ERROR_DEG
        qi = index_of_t.get(tq)
        place = place_of[qi] if qi is not None else -1
        if correct and place >= 0:
            recalled.add(place)
        # The loop's own uncertainty (PnP covariance, translation) where the events file has it.
        sigma_m = (float(np.linalg.norm([float(e[k]) for k in ("sigma_x", "sigma_y", "sigma_z")]))
                   if "sigma_x" in e else None)
        loops.append({"query_t": tq / 1e9, "candidate_t": tc / 1e9, "gt_distance_m": float(np.linalg.norm(p_q - p_c)),
                      "gt_angle_deg": rot_angle_deg(R_gt), "error_m": err_m, "error_deg": err_deg,
                      "correct": correct, "place": place, "inliers": int(e["inliers"]), "sigma_m": sigma_m,
                      "rms_px": float(e["rms_px"]) if "rms_px" in e else None,
                      "switched_off": e.get("status") == "rejected"})

    # PR curve of the candidate scores (every query's best place).
    scored = []
    for i, q in enumerate(queries):
        if q["best"] == "-1":
            continue
        j = int(q["best"])
        if j >= n or int(q["best_session"]) != 1:
            continue
        scored.append((float(q["normalised_score"]), revisit(i, j) if kf_t[j] < kf_t[i] else False))
    scored.sort(key=lambda s: -s[0])
    positives = sum(has_revisit)
    curve = []
    tp = 0
    for k, (s, label) in enumerate(scored):
        tp += 1 if label else 0
        curve.append((s, tp / (k + 1), tp / positives if positives else 0.0))
    recall_at_full_precision = 0.0
    for s, precision, recall in curve:
        if precision < 1.0:
            break
        recall_at_full_precision = recall
    outcomes = {}
    for q in queries:
        outcomes[q["outcome"]] = outcomes.get(q["outcome"], 0) + 1
    correct_loops = sum(1 for l in loops if l["correct"])
    return {
        "keyframes": n, "revisit_pairs": pairs, "revisiting_queries": positives, "places": len(places),
        "places_recalled": len(recalled), "place_recall": len(recalled) / len(places) if places else None,
        "accepted": len(loops), "correct": correct_loops,
        "precision": correct_loops / len(loops) if loops else None,
        "loops": loops, "pr_curve": curve, "score_recall_at_full_precision": recall_at_full_precision,
        "outcomes": outcomes, "overlap_checked": overlap.available,
    }


SUMMARY_RE = re.compile(r"loop closure: (\d+) keyframes.*? ([\d.]+) ms extraction \+ ([\d.]+) ms detection per keyframe"
                        r"(?:, (\d+) keyframes skipped)?")
THINNED_RE = re.compile(r"\((\d+) thinned out\)")


def evaluate_ate(supervins, gt_csv, traj, out_json, log_path):
    if run([supervins, "eval", "--gt", gt_csv, "--est", traj, "--align", "posyaw", "--json", out_json], log_path) != 0:
        return None
    with open(out_json) as f:
        return json.load(f)["ate"]["translation_m"]["rmse"]


def one_run(args, name, seq_dir, mode, run_index):
    out = os.path.join(args.out, name, f"{mode}_{args.frontend}_{run_index}")
    os.makedirs(out, exist_ok=True)
    # A learned front end needs its weights: its own config (sim_mono_imu_superpoint.yaml, ...).
    config = os.path.join(REPO, "config", f"sim_{mode}_imu.yaml" if args.frontend == "klt"
                          else f"sim_{mode}_imu_{args.frontend}.yaml")
    files = {k: os.path.join(out, f) for k, f in
             [("vio", "vio.tum"), ("loop", "loop.tum"), ("queries", "queries.csv"), ("events", "loops.csv"),
              ("stats", "stats.json"), ("log", "run.log")]}
    cmd = [args.supervins, "run", "--dataset", seq_dir, "--config", config, f"--{mode}", "--frontend", args.frontend,
           "--out", files["vio"], "--out-loop", files["loop"], "--loop-events", files["events"],
           "--loop-queries", files["queries"], "--stats", files["stats"], "--progress", "0"] + args.run_args
    if not (args.resume and os.path.exists(files["queries"])):
        start = time.time()
        rc = run(cmd, files["log"])
        log(f"{name} {mode} run {run_index}: exit {rc}, {time.time() - start:.0f} s")
        if rc != 0:
            return {"name": name, "mode": mode, "run": run_index, "exit_code": rc}
    text = open(files["log"]).read()
    m = SUMMARY_RE.search(text)
    thinned = THINNED_RE.search(text)
    gt_csv = os.path.join(seq_dir, "mav0", "state_groundtruth_estimate0", "data.csv")
    gt = load_gt(gt_csv)
    result = score_run(files["queries"], files["events"], gt, DepthOverlap(seq_dir))
    stats = json.load(open(files["stats"])) if os.path.exists(files["stats"]) else {}
    result.update({
        "name": name, "mode": mode, "run": run_index, "exit_code": 0, "frontend": args.frontend,
        "extraction_ms_per_keyframe": float(m.group(2)) if m else None,
        "ms_per_keyframe": float(m.group(3)) if m else None,
        "skipped": int(m.group(4)) if m and m.group(4) else 0,
        "thinned": int(thinned.group(1)) if thinned else 0,
        "hz": stats.get("processed_hz") or stats.get("rate_hz"),
        # How keyframes were described: the learned front end's own features, or a second extraction.
        "described_from_frontend": stats.get("loop", {}).get("described_from_frontend"),
        "extracted": stats.get("loop", {}).get("extracted"),
        "ate_vio": evaluate_ate(args.supervins, gt_csv, files["vio"], os.path.join(out, "vio.ate.json"),
                                os.path.join(out, "vio.eval.log")),
        "ate_loop": evaluate_ate(args.supervins, gt_csv, files["loop"], os.path.join(out, "loop.ate.json"),
                                 os.path.join(out, "loop.eval.log")),
    })
    return result


def generate(args, name, trajectory, preset, duration, seed):
    seq_dir = os.path.join(args.sequences, name)
    if os.path.exists(os.path.join(seq_dir, "mav0", "state_groundtruth_estimate0", "data.csv")):
        return seq_dir
    if not args.generate:
        sys.exit(f"{seq_dir}: not generated (pass --generate, or --sequence {name}=DIR)")
    os.makedirs(seq_dir, exist_ok=True)
    cmd = [args.supervins, "sim", "--preset", preset, "--seed", str(seed), "--trajectory",
           os.path.join(GT_DIR, trajectory), "--duration", str(duration), "--depth", "--out", seq_dir, "--overwrite"]
    log(f"generating {name} ({duration:.0f} s, {preset}); about 2 s of wall clock per frame pair on one core")
    if run(cmd, os.path.join(seq_dir, "sim.log")) != 0:
        sys.exit(f"{seq_dir}: supervins sim failed (see {seq_dir}/sim.log)")
    return seq_dir


def fmt(v, spec):
    return "—" if v is None else format(v, spec)


def markdown(results, command):
    lines = [f"`{command}`", "",
             "| sequence | mode | keyframes (thinned) | from front end / extracted | skipped | ms/kf (description + detection) | GT places | recalled | place recall | "
             "accepted | correct | worst loop error | median loop error (PnP sigma) | score recall @ P=1 | ATE VIO [m] | ATE loop [m] | ratio |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    several = len({r["run"] for r in results}) > 1
    for r in results:
        mode = f"{r['mode']}, run {r['run'] + 1}" if several else r["mode"]
        if r.get("exit_code"):
            lines.append(f"| {r['name']} | {mode} | run failed (exit {r['exit_code']}) |" + " |" * 14)
            continue
        worst = max(r["loops"], key=lambda l: l["error_m"]) if r["loops"] else None
        ratio = r["ate_loop"] / r["ate_vio"] if r["ate_vio"] and r["ate_loop"] is not None else None
        errors = sorted(l["error_m"] for l in r["loops"])
        sigmas = sorted(l["sigma_m"] for l in r["loops"] if l["sigma_m"] is not None)
        median = (f"{errors[len(errors) // 2]:.3f} m" + (f" ({sigmas[len(sigmas) // 2]:.3f} m)" if sigmas else "")
                  if errors else "—")
        lines.append(
            f"| {r['name']} | {mode} | {r['keyframes']} ({r['thinned']}) | "
            f"{fmt(r.get('described_from_frontend'), 'd')} / {fmt(r.get('extracted'), 'd')} | {r['skipped']} | "
            f"{fmt(r['extraction_ms_per_keyframe'], '.0f')} + {fmt(r['ms_per_keyframe'], '.0f')} | {r['places']} | {r['places_recalled']} | "
            f"{fmt(r['place_recall'] and 100 * r['place_recall'], '.0f')} % | {r['accepted']} | {r['correct']} | "
            + (f"{worst['error_m']:.3f} m / {worst['error_deg']:.1f} deg" if worst else "—") +
            f" | {median} | {100 * r['score_recall_at_full_precision']:.0f} % | {fmt(r['ate_vio'], '.4f')} | "
            f"{fmt(r['ate_loop'], '.4f')} | {fmt(ratio, '.2f')} |")
    return "\n".join(lines) + "\n"


COLOURS = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75),
           (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207)]


def plot(results, path):
    """PR curves as a PNG drawn with OpenCV (Debian's python3-opencv; no matplotlib here)."""
    import cv2
    W, H, L, R, T, B = 900, 640, 80, 30, 50, 70
    img = np.full((H, W, 3), 255, np.uint8)
    def xy(recall, precision):
        return (int(L + recall * (W - L - R)), int(H - B - precision * (H - T - B)))
    for k in range(11):
        v = k / 10
        cv2.line(img, xy(v, 0), xy(v, 1), (230, 230, 230), 1)
        cv2.line(img, xy(0, v), xy(1, v), (230, 230, 230), 1)
        cv2.putText(img, f"{v:.1f}", (xy(v, 0)[0] - 12, H - B + 20), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1)
        cv2.putText(img, f"{v:.1f}", (L - 35, xy(0, v)[1] + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1)
    cv2.rectangle(img, xy(0, 1), xy(1, 0), (0, 0, 0), 1)
    cv2.putText(img, "recall (queries with a ground-truth revisit)", (L + 200, H - 25), cv2.FONT_HERSHEY_SIMPLEX,
                0.5, (0, 0, 0), 1)
    cv2.putText(img, "precision", (10, T - 15), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1)
    cv2.putText(img, "Loop candidates: PR curve of the normalised bag-of-words score", (L + 120, T - 20),
                cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 1)
    shown = [r for r in results if not r.get("exit_code") and r["pr_curve"]]
    box_w = 390
    cv2.rectangle(img, (W - R - box_w - 10, T + 8), (W - R - 8, T + 20 + 18 * len(shown)), (255, 255, 255), -1)
    cv2.rectangle(img, (W - R - box_w - 10, T + 8), (W - R - 8, T + 20 + 18 * len(shown)), (160, 160, 160), 1)
    k = 0
    for r in shown:
        colour = COLOURS[k % len(COLOURS)][::-1]
        pts = np.array([xy(c[2], c[1]) for c in r["pr_curve"]], np.int32)
        cv2.polylines(img, [pts], False, colour, 2, cv2.LINE_AA)
        label = f"{r['name']} {r['mode']} run {r['run']}: recall@P=1 {100 * r['score_recall_at_full_precision']:.0f} %"
        y = T + 26 + 18 * k
        x = W - R - box_w
        cv2.line(img, (x, y - 4), (x + 25, y - 4), colour, 2)
        cv2.putText(img, label, (x + 32, y), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (0, 0, 0), 1, cv2.LINE_AA)
        k += 1
    cv2.imwrite(path, img)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--supervins", default=os.path.join(REPO, "build", "bin", "supervins"))
    p.add_argument("--out", default=os.path.join(REPO, "build", "bench-loop-recall"))
    p.add_argument("--sequences", default=os.path.join(REPO, "build", "loop-recall-sequences"),
                   help="where the flights are (or are generated with --generate)")
    p.add_argument("--set", choices=["small", "full"], default="small")
    p.add_argument("--sequence", action="append", default=[], metavar="NAME=DIR",
                   help="score this existing sequence instead of the set (repeatable)")
    p.add_argument("--generate", action="store_true", help="generate missing flights with supervins sim --depth")
    p.add_argument("--modes", default="mono,stereo")
    p.add_argument("--frontend", default="klt")
    p.add_argument("--runs", type=int, default=1)
    p.add_argument("--resume", action="store_true", help="score runs whose outputs are there without running again")
    p.add_argument("--run-arg", dest="run_args", action="append", default=[],
                   help="extra argument for supervins run (repeatable)")
    p.add_argument("--markdown")
    p.add_argument("--json")
    p.add_argument("--png")
    p.add_argument("--check", action="store_true",
                   help="exit 1 unless no false loop was accepted and place recall >= 50 %% (normal) / 30 %% (others)")
    args = p.parse_args()
    if not os.path.exists(args.supervins):
        p.error(f"--supervins {args.supervins}: no such file")
    if args.runs < 1:
        p.error("--runs must be >= 1")
    modes = [m for m in args.modes.split(",") if m]
    for m in modes:
        if m not in ("mono", "stereo"):
            p.error(f"--modes: unknown mode '{m}' (mono, stereo)")
    sequences = []
    for s in args.sequence:
        name, sep, d = s.partition("=")
        if not sep or not os.path.isdir(d):
            p.error(f"--sequence {s}: expected NAME=DIR with an existing DIR")
        sequences.append((name, d))
    if not sequences:
        for name, trajectory, preset, duration, seed in (SMALL if args.set == "small" else FULL):
            sequences.append((name, generate(args, name, trajectory, preset, duration, seed)))
    results = []
    for name, d in sequences:
        for mode in modes:
            for k in range(args.runs):
                results.append(one_run(args, name, d, mode, k))
    # --resume only rescores runs already made: the command that reproduces them leaves it out.
    command = " ".join(["bench/loop_recall.py"] + [a for a in sys.argv[1:] if a != "--resume"])
    table = markdown(results, command)
    print(table)
    if args.markdown:
        open(args.markdown, "w").write(table)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"thresholds": {"exclude_recent_s": EXCLUDE_RECENT_S, "revisit_distance_m": REVISIT_DISTANCE_M,
                                      "revisit_angle_deg": REVISIT_ANGLE_DEG, "min_overlap": MIN_OVERLAP,
                                      "place_gap_s": PLACE_GAP_S, "place_size_m": PLACE_SIZE_M,
                                      "loop_max_error_m": LOOP_MAX_ERROR_M, "loop_max_error_deg": LOOP_MAX_ERROR_DEG},
                       "results": results}, f, indent=1)
    if args.png:
        plot(results, args.png)
    if args.check:
        bad = []
        for r in results:
            if r.get("exit_code"):
                bad.append(f"{r['name']} {r['mode']}: run failed")
                continue
            if r["correct"] != r["accepted"]:
                bad.append(f"{r['name']} {r['mode']}: {r['accepted'] - r['correct']} false loops accepted")
            target = 0.5 if "normal" in r["name"] else 0.3
            if r["place_recall"] is not None and r["place_recall"] < target:
                bad.append(f"{r['name']} {r['mode']}: place recall {100 * r['place_recall']:.0f} % < {100 * target:.0f} %")
        for b in bad:
            log(b)
        return 1 if bad else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
