#!/usr/bin/python3
"""Realism check: image statistics of a real EuRoC/ASL clip against simulated ones (issue 14, item 2).

    /usr/bin/python3 bench/realism_check.py --real DIR --sim DIR [--sim DIR ...] [--label NAME ...]
        [--real-label NAME] [--cam cam0] [--stride 1] [--klt-stride 5] [--tolerance 0.25]
        [--json OUT.json] [--markdown OUT.md]

Every folder is an EuRoC/ASL dataset: DIR/mav0/<cam>/data.csv lists the images
(`timestamp,filename`, '#' lines are comments) in DIR/mav0/<cam>/data/. The first folder (--real)
is the reference; each --sim gets a column, the ratio sim/real and whether it is within
+-tolerance (25 %). The table goes to stdout (and --markdown), every number and the parameters to
--json. Errors (a missing folder, data.csv or image, an image that cannot be read) print one line
naming the file and exit 1.

Statistics (per folder, over every --stride-th frame; grey levels in DN, 8-bit):

- brightness: mean over frames of the image mean; the std over frames of the image mean; the
  mean over frames of the within-image std.
- noise (flat regions): Immerkaer's fast noise estimate (J. Immerkaer, "Fast noise variance
  estimation", CVIU 1996) restricted to flat blocks: the image is convolved with
  [[1,-2,1],[-2,4,-2],[1,-2,1]] (which cancels any f(x) + g(y), so locally linear shading and
  straight ramps), and sigma = sqrt(pi/2) / 6 x mean |response|, taken over the pixels of the
  10 % of 8x8 blocks with the lowest gradient energy, where the energy is the mean squared Sobel
  gradient of the image after a Gaussian blur (sigma 2 px; the blur keeps the block choice from
  favouring blocks whose noise happens to be low). Blocks with a clipped pixel (<= 1 or >= 254 DN)
  are left out (clipping removes noise). Median over frames. Also the mean DN of those blocks
  (noise depends on the signal), and the noise at a fixed level: the same estimate pooled over the
  flat blocks of all frames whose mean is in 64-128 DN (n/a with fewer than 20 such blocks); the
  JSON has the whole noise-vs-level curve (32 DN bins). Single frames: no temporal averaging is
  needed. The estimate includes the 8-bit quantisation (0.29 DN: 1 DN of Gaussian noise reads
  1.04).
- gradient: Sobel 3x3 magnitude divided by 8 (so DN per pixel: a ramp of 1 DN/px gives 1),
  percentiles 50, 90, 99 of all pixels of all frames pooled (1-px border left out; histogram bins
  of 1/64 DN/px); the share of pixels below --low-grad (2 DN/px) and below 8 DN/px.
- Shi-Tomasi corners at VINS-Fusion's settings (config/euroc_mono_imu.yaml: max_cnt 150,
  min_dist 30; quality 0.01 as VINS-Fusion's feature_tracker): cv2.goodFeaturesToTrack count per
  frame (mean); the same without the 150 cap (how many corners the 1 % relative quality lets
  through: one very strong corner, e.g. a lamp, raises the bar for all); the share of the 8x5
  grid cells (94x96 px) holding a capped corner; the median Shi-Tomasi score at the capped
  corners: the smaller eigenvalue of the 3x3 mean of the structure tensor of the Sobel/8
  gradients, in (DN/px)^2 (how strong the corners are in absolute terms).
- KLT: from every --klt-stride-th start frame i (with i + 10 frames left), detect as above, track
  frame to frame with cv2.calcOpticalFlowPyrLK (21x21, maxLevel 3) and back from the new frame
  (VINS-Fusion's flow_back: initial guess = the forward result's origin), keep a point when both
  directions succeed, the backward result is within 0.5 px of where it started and it stays
  inside the image (1 px border, VINS' inBorder). Survival after k = 1, 5, 10 frames = surviving
  points / detected points, summed over start frames. VINS-Fusion's fundamental-matrix RANSAC is
  not applied (it needs the motion, not the images). The forward-backward error: median, over
  every point tracked both ways at the first step (1-frame gap) of every start, of the distance
  between the start point and its backward track (before the 0.5 px cut).
- other: share of saturated (>= 250 DN) and near-black (<= 10 DN) pixels; the median and the
  90th percentile over consecutive frames of |mean(i+1) - mean(i)| (exposure steps, lights);
  spatial contrast: the mean over frames of p95 / p5 of the 32x32 block means (bright lamps next
  to dark corners give a large ratio, an evenly lit room a small one); the within-image dynamic
  range p99 - p1 (DN, of the grey-level histogram).

The ratio is sim / real; "within" is |ratio - 1| <= tolerance. A statistic that is 0 in both
folders counts as within; 0 in the real folder only gives ratio inf.
"""

import argparse
import json
import math
import os
import subprocess
import sys
import time

import cv2
import numpy as np

VINS_MAX_CNT = 150
VINS_MIN_DIST = 30
VINS_QUALITY = 0.01
KLT_WIN = (21, 21)
KLT_LEVELS = 3
FB_MAX_PX = 0.5
KLT_STEPS = (1, 5, 10)
BLOCK = 8
FLAT_SHARE = 0.10
FLAT_BLUR_SIGMA = 2.0
CONTRAST_BLOCK = 32
GRAD_BIN = 1.0 / 64.0
GRAD_MAX = 400.0  # Sobel/8 magnitude of 8-bit images is at most 255 sqrt(2)
IMMERKAER = np.array([[1, -2, 1], [-2, 4, -2], [1, -2, 1]], np.float32)
IMMERKAER_SCALE = math.sqrt(math.pi / 2.0) / 6.0  # sigma = this x E|response| for white Gaussian noise
NOISE_LEVEL_BIN = 32  # DN: the noise-vs-level curve's bins
NOISE_BAND = (64, 128)  # DN: the band of the "noise at a fixed level" row


class CheckError(Exception):
    pass


# -- reading ------------------------------------------------------------------------------------
def image_list(folder: str, cam: str):
    if not os.path.isdir(folder):
        raise CheckError(f"{folder}: no such folder")
    root = os.path.join(folder, "mav0")
    if not os.path.isdir(root):
        raise CheckError(f"{root}: no such folder (expected an EuRoC/ASL dataset)")
    csv = os.path.join(root, cam, "data.csv")
    if not os.path.isfile(csv):
        raise CheckError(f"{csv}: no such file")
    files = []
    with open(csv, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            parts = [p.strip() for p in line.split(",")]
            if len(parts) < 2 or not parts[1]:
                raise CheckError(f"{csv}:{n}: expected 'timestamp,filename'")
            try:
                stamp = int(parts[0])
            except ValueError:
                raise CheckError(f"{csv}:{n}: bad timestamp '{parts[0]}'") from None
            files.append((stamp, os.path.join(root, cam, "data", parts[1])))
    if len(files) < 2:
        raise CheckError(f"{csv}: lists {len(files)} image(s), at least 2 are needed")
    return csv, files


def read_grey(path: str) -> np.ndarray:
    if not os.path.isfile(path):
        raise CheckError(f"{path}: no such file")
    img = cv2.imread(path, cv2.IMREAD_UNCHANGED)
    if img is None:
        raise CheckError(f"{path}: cannot be read as an image")
    if img.dtype != np.uint8:
        raise CheckError(f"{path}: {img.dtype} image, expected 8-bit")
    if img.ndim == 3:
        img = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY if img.shape[2] == 3 else cv2.COLOR_BGRA2GRAY)
    return img


# -- per-frame statistics -----------------------------------------------------------------------
def block_means(a: np.ndarray, b: int) -> np.ndarray:
    """Means of the b x b blocks (the image cropped to whole blocks): INTER_AREA at an integer
    factor averages exactly the blocks."""
    h, w = (a.shape[0] // b) * b, (a.shape[1] // b) * b
    return cv2.resize(np.ascontiguousarray(a[:h, :w], np.float32), (w // b, h // b), interpolation=cv2.INTER_AREA)


def flat_noise(img: np.ndarray):
    """Immerkaer's estimate over the flattest 8x8 blocks: (sigma DN, mean DN of those blocks,
    per selected block: its mean DN and its mean |response|)."""
    f = img.astype(np.float32)
    resp = np.abs(cv2.filter2D(f, -1, IMMERKAER, borderType=cv2.BORDER_REFLECT))
    blurred = cv2.GaussianBlur(f, (0, 0), FLAT_BLUR_SIGMA, borderType=cv2.BORDER_REFLECT)
    gx = cv2.Sobel(blurred, cv2.CV_32F, 1, 0, ksize=3, scale=0.125)
    gy = cv2.Sobel(blurred, cv2.CV_32F, 0, 1, ksize=3, scale=0.125)
    energy = block_means(cv2.magnitude(gx, gy) ** 2, BLOCK).astype(np.float64)
    # Interior blocks only (the filters reflect at the border).
    energy[0, :] = energy[-1, :] = energy[:, 0] = energy[:, -1] = np.inf
    clipped = block_means(((img <= 1) | (img >= 254)).astype(np.float32), BLOCK) > 0
    energy[clipped] = np.inf
    valid = np.isfinite(energy)
    if valid.sum() < 10:
        return float("nan"), float("nan"), np.zeros(0), np.zeros(0)
    n = max(1, int(round(FLAT_SHARE * energy.size)))
    n = min(n, int(valid.sum()))
    order = np.argsort(energy, axis=None)[:n]
    sel = np.unravel_index(order, energy.shape)
    level = block_means(f, BLOCK)[sel]
    r = block_means(resp, BLOCK)[sel]
    sigma = IMMERKAER_SCALE * float(r.mean())
    return sigma, float(level.mean()), level, r


def sobel_dn(img: np.ndarray):
    """Sobel 3x3 derivatives divided by 8: DN per pixel."""
    f = img.astype(np.float32)
    gx = cv2.Sobel(f, cv2.CV_32F, 1, 0, ksize=3, scale=0.125, borderType=cv2.BORDER_REFLECT)
    gy = cv2.Sobel(f, cv2.CV_32F, 0, 1, ksize=3, scale=0.125, borderType=cv2.BORDER_REFLECT)
    return gx, gy


def detect_all(img: np.ndarray) -> np.ndarray:
    """Every corner goodFeaturesToTrack accepts at VINS' quality and distance, strongest first:
    its greedy selection makes the first max_cnt of them exactly what maxCorners=max_cnt returns."""
    pts = cv2.goodFeaturesToTrack(img, 0, VINS_QUALITY, VINS_MIN_DIST)
    return np.zeros((0, 1, 2), np.float32) if pts is None else pts.astype(np.float32)


def shi_tomasi_score(gx: np.ndarray, gy: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Smaller eigenvalue of the 3x3-mean structure tensor at the points, (DN/px)^2."""
    h, w = gx.shape
    xi = np.clip(np.round(pts[:, 0, 0]).astype(int), 1, w - 2)
    yi = np.clip(np.round(pts[:, 0, 1]).astype(int), 1, h - 2)
    dy, dx = np.mgrid[-1:2, -1:2]
    ys, xs = yi[:, None] + dy.ravel()[None, :], xi[:, None] + dx.ravel()[None, :]
    a, b = gx[ys, xs], gy[ys, xs]
    sxx, syy, sxy = (a * a).mean(axis=1), (b * b).mean(axis=1), (a * b).mean(axis=1)
    return 0.5 * (sxx + syy) - np.sqrt(0.25 * (sxx - syy) ** 2 + sxy * sxy)


def in_border(pts: np.ndarray, shape) -> np.ndarray:
    x, y = pts[:, 0, 0], pts[:, 0, 1]
    h, w = shape
    return (x >= 1) & (x < w - 1) & (y >= 1) & (y < h - 1)


def klt_step(prev: np.ndarray, nxt: np.ndarray, pts: np.ndarray):
    """VINS-Fusion's tracking of pts from prev to nxt: (new points, kept mask, fb distances, fb-valid mask)."""
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 30, 0.01)
    fwd, st, _ = cv2.calcOpticalFlowPyrLK(prev, nxt, pts, None, winSize=KLT_WIN, maxLevel=KLT_LEVELS, criteria=crit)
    back, st_b, _ = cv2.calcOpticalFlowPyrLK(nxt, prev, fwd, pts.copy(), winSize=KLT_WIN, maxLevel=KLT_LEVELS,
                                             criteria=crit, flags=cv2.OPTFLOW_USE_INITIAL_FLOW)
    both = (st[:, 0] == 1) & (st_b[:, 0] == 1)
    dist = np.linalg.norm((back - pts)[:, 0, :], axis=1)
    kept = both & (dist <= FB_MAX_PX) & in_border(fwd, prev.shape)
    return fwd, kept, dist, both


# -- one folder ---------------------------------------------------------------------------------
def analyse(folder: str, cam: str, stride: int, klt_stride: int, low_grad: float) -> dict:
    t0 = time.time()
    csv, files = image_list(folder, cam)
    frames = [read_grey(p) for _, p in files]
    shape = frames[0].shape
    for (_, p), img in zip(files, frames):
        if img.shape != shape:
            raise CheckError(f"{p}: {img.shape[1]}x{img.shape[0]}, the first image is {shape[1]}x{shape[0]}")
    used = list(range(0, len(frames), stride))

    means, stds, noises, flat_means, sats, blacks, contrasts, ranges = ([] for _ in range(8))
    block_levels, block_resp = [], []
    corners, corners_free, coverage, scores = [], [], [], []
    nbins = int(GRAD_MAX / GRAD_BIN) + 1
    hist = np.zeros(nbins, np.int64)
    detections = {}
    npx = shape[0] * shape[1]
    for i in used:
        img = frames[i]
        m, sd = cv2.meanStdDev(img)
        means.append(float(m[0, 0]))
        stds.append(float(sd[0, 0]))
        s, m, bl, br = flat_noise(img)
        noises.append(s)
        flat_means.append(m)
        block_levels.append(bl)
        block_resp.append(br)
        grey = np.bincount(img.ravel(), minlength=256)
        sats.append(float(grey[250:].sum()) / npx)
        blacks.append(float(grey[:11].sum()) / npx)
        grey_cdf = np.cumsum(grey) / npx
        ranges.append(float(np.searchsorted(grey_cdf, 0.99) - np.searchsorted(grey_cdf, 0.01)))
        bm = block_means(img, CONTRAST_BLOCK)
        p5, p95 = np.percentile(bm, [5, 95])
        contrasts.append(float(p95 / max(p5, 1.0)))
        gx, gy = sobel_dn(img)
        mag = cv2.magnitude(gx, gy)[1:-1, 1:-1]
        hist += np.bincount(np.minimum((mag * (1.0 / GRAD_BIN)).astype(np.int32), nbins - 1).ravel(),
                            minlength=nbins)
        every = detect_all(img)
        pts = every[:VINS_MAX_CNT]
        detections[i] = pts
        corners.append(len(pts))
        corners_free.append(len(every))
        if len(pts):
            cx = np.minimum((pts[:, 0, 0] * 8 / shape[1]).astype(int), 7)
            cy = np.minimum((pts[:, 0, 1] * 5 / shape[0]).astype(int), 4)
            coverage.append(len(set(zip(cx.tolist(), cy.tolist()))) / 40.0)
            scores.append(float(np.median(shi_tomasi_score(gx, gy, pts))))
        else:
            coverage.append(0.0)
    cdf = np.cumsum(hist) / hist.sum()
    centres = (np.arange(nbins) + 0.5) * GRAD_BIN

    def grad_pct(q):
        return float(centres[int(np.searchsorted(cdf, q / 100.0))])

    def share_below(thr):
        return float(cdf[max(0, int(round(thr / GRAD_BIN)) - 1)])

    # Noise against the signal level (shot noise grows with it): the flat blocks of all frames,
    # pooled per NOISE_LEVEL_BIN-DN bin of their mean.
    block_levels = np.concatenate(block_levels)
    block_resp = np.concatenate(block_resp)
    noise_curve = []
    for lo in range(0, 256, NOISE_LEVEL_BIN):
        m = (block_levels >= lo) & (block_levels < lo + NOISE_LEVEL_BIN)
        if m.sum():
            noise_curve.append({"level_dn": [lo, lo + NOISE_LEVEL_BIN], "blocks": int(m.sum()),
                                "noise_std": IMMERKAER_SCALE * float(block_resp[m].mean())})
    band = (block_levels >= NOISE_BAND[0]) & (block_levels < NOISE_BAND[1])
    noise_band = IMMERKAER_SCALE * float(block_resp[band].mean()) if band.sum() >= 20 else float("nan")

    all_means = np.array([cv2.mean(f)[0] for f in frames])
    delta = np.abs(np.diff(all_means))

    # KLT survival. The points of every start still running are tracked together, one LK call
    # per frame pair and direction (LK tracks each point on its own: the same result as one call
    # per start).
    steps = max(KLT_STEPS)
    starts = list(range(0, len(frames) - steps, klt_stride))
    start_set = set(starts)
    detected, alive_at = 0, {k: 0 for k in KLT_STEPS}
    fb = []
    active = {}  # start frame -> points in the current frame
    for j in range(len(frames) - 1):
        if j in start_set:
            pts = detections.get(j)
            if pts is None:
                pts = detect_all(frames[j])[:VINS_MAX_CNT]
            if len(pts):
                detected += len(pts)
                active[j] = pts
        if not active:
            continue
        keys = sorted(active)
        sizes = [len(active[k]) for k in keys]
        moved, kept, dist, both = klt_step(frames[j], frames[j + 1], np.concatenate([active[k] for k in keys]))
        offset = 0
        for k, n in zip(keys, sizes):
            sl = slice(offset, offset + n)
            offset += n
            age = j + 1 - k
            if age == 1:
                fb.extend(dist[sl][both[sl]].tolist())
            left = moved[sl][kept[sl]]
            if age in alive_at:
                alive_at[age] += len(left)
            if age >= steps or not len(left):
                del active[k]
            else:
                active[k] = left
    stats = {
        "brightness_mean": float(np.mean(means)),
        "brightness_std_over_frames": float(np.std(means)),
        "brightness_std_within_image": float(np.mean(stds)),
        "noise_flat_std": float(np.nanmedian(noises)) if np.isfinite(noises).any() else float("nan"),
        "noise_flat_blocks_mean_dn": float(np.nanmedian(flat_means)) if np.isfinite(flat_means).any() else float("nan"),
        "noise_flat_std_64_128": noise_band,
        "grad_p50": grad_pct(50),
        "grad_p90": grad_pct(90),
        "grad_p99": grad_pct(99),
        "grad_low_share": share_below(low_grad),
        "grad_below8_share": share_below(8.0),
        "corners_vins": float(np.mean(corners)),
        "corners_uncapped": float(np.mean(corners_free)),
        "corner_grid_coverage": float(np.mean(coverage)),
        "corner_score_median": float(np.median(scores)) if scores else 0.0,
        "klt_survival_1": alive_at[1] / detected if detected else 0.0,
        "klt_survival_5": alive_at[5] / detected if detected else 0.0,
        "klt_survival_10": alive_at[10] / detected if detected else 0.0,
        "klt_fb_error_median_px": float(np.median(fb)) if fb else float("nan"),
        "saturated_share": float(np.mean(sats)),
        "near_black_share": float(np.mean(blacks)),
        "brightness_delta_median": float(np.median(delta)),
        "brightness_delta_p90": float(np.percentile(delta, 90)),
        "block_contrast_p95_p5": float(np.mean(contrasts)),
        "dynamic_range_p99_p1": float(np.mean(ranges)),
    }
    return {
        "folder": os.path.abspath(folder),
        "data_csv": csv,
        "frames": len(frames),
        "frames_used": len(used),
        "resolution": [shape[1], shape[0]],
        "first_stamp_ns": files[0][0],
        "last_stamp_ns": files[-1][0],
        "klt_starts": len(starts),
        "klt_points_detected": detected,
        "noise_vs_level": noise_curve,
        "noise_band_blocks": int(band.sum()),
        "seconds": round(time.time() - t0, 2),
        "stats": stats,
    }


# Table rows: key, label, format.
ROWS = [
    ("brightness_mean", "mean brightness (DN)", "{:.1f}"),
    ("brightness_std_over_frames", "std over frames of the image mean (DN)", "{:.2f}"),
    ("brightness_std_within_image", "mean within-image std (DN)", "{:.1f}"),
    ("noise_flat_std", "noise std in flat blocks, Immerkaer (DN)", "{:.2f}"),
    ("noise_flat_blocks_mean_dn", "mean level of those flat blocks (DN)", "{:.1f}"),
    ("noise_flat_std_64_128", "noise std in the flat blocks at 64-128 DN (DN)", "{:.2f}"),
    ("grad_p50", "Sobel magnitude p50 (DN/px)", "{:.2f}"),
    ("grad_p90", "Sobel magnitude p90 (DN/px)", "{:.2f}"),
    ("grad_p99", "Sobel magnitude p99 (DN/px)", "{:.2f}"),
    ("grad_low_share", "share of pixels below {low} DN/px", "{:.3f}"),
    ("grad_below8_share", "share of pixels below 8 DN/px", "{:.3f}"),
    ("corners_vins", "Shi-Tomasi corners per frame (150, 0.01, 30)", "{:.1f}"),
    ("corners_uncapped", "Shi-Tomasi corners per frame, no cap", "{:.1f}"),
    ("corner_grid_coverage", "share of 8x5 grid cells with a corner", "{:.3f}"),
    ("corner_score_median", "median Shi-Tomasi score at the corners ((DN/px)^2)", "{:.1f}"),
    ("klt_survival_1", "KLT survival after 1 frame", "{:.3f}"),
    ("klt_survival_5", "KLT survival after 5 frames", "{:.3f}"),
    ("klt_survival_10", "KLT survival after 10 frames", "{:.3f}"),
    ("klt_fb_error_median_px", "KLT forward-backward error, median (px)", "{:.3f}"),
    ("saturated_share", "share of saturated pixels (>= 250)", "{:.4f}"),
    ("near_black_share", "share of near-black pixels (<= 10)", "{:.4f}"),
    ("brightness_delta_median", "median abs frame-to-frame change of the mean (DN)", "{:.3f}"),
    ("brightness_delta_p90", "p90 abs frame-to-frame change of the mean (DN)", "{:.3f}"),
    ("block_contrast_p95_p5", "32x32 block means, p95 / p5", "{:.2f}"),
    ("dynamic_range_p99_p1", "pixel p99 - p1 (DN)", "{:.1f}"),
]


def ratio(sim: float, real: float) -> float:
    if not (math.isfinite(sim) and math.isfinite(real)):
        return float("nan")
    if real == 0.0:
        return 1.0 if sim == 0.0 else float("inf")
    return sim / real


def json_safe(x):
    """NaN and inf are not JSON: null (with the reason in the table: n/a, inf)."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_safe(v) for v in x]
    return x


def git_commit() -> str:
    try:
        here = os.path.dirname(os.path.abspath(__file__))
        out = subprocess.run(["git", "-C", here, "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                             timeout=10)
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def fmt(value: float, f: str) -> str:
    if isinstance(value, float) and not math.isfinite(value):
        return "n/a" if math.isnan(value) else "inf"
    return f.format(value)


def markdown(results, labels, tolerance, low_grad) -> str:
    real = results[0]["stats"]
    head = ["statistic", labels[0]]
    for lab in labels[1:]:
        head += [lab, "ratio", "±{:.0f} %".format(tolerance * 100)]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for key, name, f in ROWS:
        row = [name.format(low=fmt(low_grad, "{:g}")), fmt(real[key], f)]
        for r in results[1:]:
            v = r["stats"][key]
            q = ratio(v, real[key])
            ok = math.isfinite(q) and abs(q - 1.0) <= tolerance
            row += [fmt(v, f), fmt(q, "{:.2f}"), "yes" if ok else "**no**"]
        lines.append("| " + " | ".join(row) + " |")
    counts = []
    for lab, r in zip(labels[1:], results[1:]):
        n = sum(1 for key, _, _ in ROWS
                if math.isfinite(ratio(r["stats"][key], real[key]))
                and abs(ratio(r["stats"][key], real[key]) - 1.0) <= tolerance)
        counts.append(f"{lab}: {n}/{len(ROWS)} within")
    lines.append("")
    lines.append("Frames: " + ", ".join(f"{lab} {r['frames_used']}/{r['frames']} ({r['klt_starts']} KLT starts, "
                                        f"{r['seconds']:.1f} s)" for lab, r in zip(labels, results))
                 + ". " + "; ".join(counts) + ".")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--real", required=True, help="the real EuRoC/ASL folder (the reference)")
    ap.add_argument("--sim", action="append", required=True, help="a simulated EuRoC/ASL folder (repeatable)")
    ap.add_argument("--label", action="append", default=[], help="a name per --sim, in order")
    ap.add_argument("--real-label", default="real")
    ap.add_argument("--cam", default="cam0")
    ap.add_argument("--stride", type=int, default=1, help="use every N-th frame for the per-frame statistics")
    ap.add_argument("--klt-stride", type=int, default=5, help="start a KLT run at every N-th frame")
    ap.add_argument("--low-grad", type=float, default=2.0, help="low-gradient threshold, DN/px (Sobel/8)")
    ap.add_argument("--tolerance", type=float, default=0.25)
    ap.add_argument("--json", help="write every number here")
    ap.add_argument("--markdown", help="write the table here")
    args = ap.parse_args(argv)
    if args.label and len(args.label) != len(args.sim):
        ap.error(f"{len(args.label)} --label for {len(args.sim)} --sim")
    if args.stride < 1 or args.klt_stride < 1:
        ap.error("--stride and --klt-stride must be >= 1")
    labels = [args.real_label] + (args.label or [os.path.basename(os.path.normpath(s)) for s in args.sim])
    folders = [args.real] + args.sim
    try:
        for folder in folders:  # every folder and list first: a typo fails before minutes of work
            image_list(folder, args.cam)
        results = []
        for lab, folder in zip(labels, folders):
            print(f"realism_check: {lab}: {folder}", file=sys.stderr)
            results.append(analyse(folder, args.cam, args.stride, args.klt_stride, args.low_grad))
    except CheckError as e:
        print(f"realism_check: error: {e}", file=sys.stderr)
        return 1
    table = markdown(results, labels, args.tolerance, args.low_grad)
    print(table, end="")
    doc = {
        "commit": git_commit(),
        "parameters": {"cam": args.cam, "stride": args.stride, "klt_stride": args.klt_stride,
                       "low_grad_dn_per_px": args.low_grad, "tolerance": args.tolerance,
                       "vins": {"max_cnt": VINS_MAX_CNT, "quality": VINS_QUALITY, "min_dist": VINS_MIN_DIST},
                       "klt": {"win": list(KLT_WIN), "max_level": KLT_LEVELS, "fb_max_px": FB_MAX_PX}},
        "folders": {lab: r for lab, r in zip(labels, results)},
        "ratios": {lab: {key: ratio(r["stats"][key], results[0]["stats"][key]) for key, _, _ in ROWS}
                   for lab, r in zip(labels[1:], results[1:])},
    }
    try:
        for path, text in ((args.json, json.dumps(json_safe(doc), indent=1, allow_nan=False) + "\n"), (args.markdown, table)):
            if path:
                os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
                with open(path, "w", encoding="utf-8") as f:
                    f.write(text)
    except OSError as e:
        print(f"realism_check: error: {e.filename}: {e.strerror}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
