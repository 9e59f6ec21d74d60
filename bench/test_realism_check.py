#!/usr/bin/python3
"""Checks of bench/realism_check.py on hand-made EuRoC folders (a few seconds): can it fail? yes.

    /usr/bin/python3 bench/test_realism_check.py [--scratch DIR]

Two 12-frame 320x240 folders of one known scene (a smooth shading ramp, with textured rectangles
on the right half and a 255 DN patch of known area), shifted by (1.5, 0.5) px per frame
(sub-pixel, by warpAffine of the noise-free scene), with Gaussian noise of std 3 DN ("A") and
1 DN ("B") added, rounded and clipped. Checks: the flat-region noise estimate (also the one at
64-128 DN) is within 12 % of the std that was added (in each folder, so it follows the noise and is not a constant), the
ratio B/A of it is ~1/3 and flagged out of +-25 %; the mean brightness equals the images' mean;
the saturated share is the patch's share; KLT survival after 10 frames is high (>= 0.9) and the
forward-backward error small on this pure shift; a third folder whose textured rectangles are
new in every frame (nothing to track) drops the survival below 0.5; a missing folder, a missing data.csv and an unreadable image each exit 1
with a message naming the path (the first as a command, the others in this process through
main()). Exits non-zero on a failure.
"""

import argparse
import contextlib
import io
import json
import os
import shutil
import subprocess
import sys
import tempfile

import cv2
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import realism_check  # noqa: E402
SCRIPT = os.path.join(HERE, "realism_check.py")
W, H, FRAMES = 320, 240, 12
SHIFT = (1.5, 0.5)
PATCH = (20, 20, 40, 30)  # x, y, w, h of the 255 DN patch (in the frame, moves with the scene)
FAILURES = []


def check(ok: bool, what: str) -> None:
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        FAILURES.append(what)


def scene(rng) -> np.ndarray:
    """Noise-free scene, larger than a frame by the total shift."""
    sw, sh = W + 40, H + 20
    x = np.arange(sw, dtype=np.float32)[None, :]
    y = np.arange(sh, dtype=np.float32)[:, None]
    img = 60.0 + 0.15 * x + 0.1 * y + np.zeros((sh, sw), np.float32)  # smooth ramp: 60..~140 DN
    for _ in range(70):  # textured right half: rectangles of random grey
        x0 = int(rng.integers(sw // 2, sw - 20))
        y0 = int(rng.integers(0, sh - 20))
        img[y0:y0 + int(rng.integers(6, 20)), x0:x0 + int(rng.integers(6, 20))] = float(rng.uniform(30, 200))
    img = cv2.GaussianBlur(img, (0, 0), 0.8)
    return img


def write_folder(root: str, noise_std: float, seed: int, new_scene_per_frame=False) -> dict:
    rng = np.random.default_rng(seed)
    base = scene(np.random.default_rng(1))
    cam = os.path.join(root, "mav0", "cam0")
    os.makedirs(os.path.join(cam, "data"))
    rows, means, sats = ["#timestamp [ns],filename"], [], []
    frames = []
    for i in range(FRAMES):
        if new_scene_per_frame:
            base = scene(np.random.default_rng(100 + i))
        m = np.float32([[1, 0, SHIFT[0] * i], [0, 1, SHIFT[1] * i]])
        clean = cv2.warpAffine(base, m, (W, H), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)
        px, py, pw, ph = PATCH
        clean[py:py + ph, px:px + pw] = 300.0  # saturates at 255 whatever the noise
        img = np.clip(np.round(clean + rng.normal(0, noise_std, clean.shape)), 0, 255).astype(np.uint8)
        frames.append(img)
    for i, img in enumerate(frames):
        stamp = 1_000_000_000_000_000_000 + i * 50_000_000
        cv2.imwrite(os.path.join(cam, "data", f"{stamp}.png"), img)
        rows.append(f"{stamp},{stamp}.png")
        means.append(float(img.mean()))
        sats.append(float((img >= 250).mean()))
    with open(os.path.join(cam, "data.csv"), "w") as f:
        f.write("\n".join(rows) + "\n")
    return {"mean": float(np.mean(means)), "saturated": float(np.mean(sats))}


def run(*args):
    """The script in this process (one import of cv2 for all the cases): (status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = realism_check.main(list(args))
    return rc, out.getvalue(), err.getvalue()


def run_process(*args):
    """The script as a command, for its exit status."""
    p = subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True, timeout=120)
    return p.returncode, p.stdout, p.stderr


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scratch", help="keep the folders here (default: a temporary folder, removed)")
    args = ap.parse_args()
    tmp = args.scratch or tempfile.mkdtemp(prefix="realism_check_test_")
    try:
        a, b, c = (os.path.join(tmp, n) for n in ("A", "B", "C"))
        for d in (a, b, c):
            shutil.rmtree(d, ignore_errors=True)
        truth_a = write_folder(a, 3.0, 11)
        write_folder(b, 1.0, 12)
        write_folder(c, 3.0, 13, new_scene_per_frame=True)  # nothing to track
        out = os.path.join(tmp, "out.json")
        rc, stdout, stderr = run("--real", a, "--sim", b, "--sim", c, "--label", "B", "--label", "C",
                                 "--klt-stride", "1", "--json", out)
        check(rc == 0, f"runs on the hand-made folders (rc {rc}) {stderr.strip()[-300:]}")
        if rc != 0:
            return 1
        doc = json.load(open(out))
        sa = doc["folders"]["real"]["stats"]
        sb = doc["folders"]["B"]["stats"]
        sc = doc["folders"]["C"]["stats"]
        print(stdout)
        check(abs(sa["noise_flat_std"] - 3.0) <= 0.12 * 3.0, f"noise estimate {sa['noise_flat_std']:.3f} ~ 3 DN")
        check(abs(sb["noise_flat_std"] - 1.0) <= 0.12 * 1.0, f"noise estimate {sb['noise_flat_std']:.3f} ~ 1 DN")
        check(abs(sa["noise_flat_std_64_128"] - 3.0) <= 0.12 * 3.0,
              f"noise estimate at 64-128 DN {sa['noise_flat_std_64_128']:.3f} ~ 3 DN")
        q = doc["ratios"]["B"]["noise_flat_std"]
        check(0.28 <= q <= 0.40, f"noise ratio B/A {q:.3f} ~ 1/3")
        noise_row = [ln for ln in stdout.splitlines() if ln.startswith("| noise std in flat blocks, Immerkaer")]
        check(len(noise_row) == 1 and noise_row[0].split("|")[5].strip() == "**no**",
              "the table flags the noise ratio as outside +-25 %")
        check(abs(sa["brightness_mean"] - truth_a["mean"]) < 1e-6,
              f"mean brightness {sa['brightness_mean']:.3f} = {truth_a['mean']:.3f}")
        check(abs(sa["saturated_share"] - truth_a["saturated"]) < 1e-9 and
              abs(sa["saturated_share"] - PATCH[2] * PATCH[3] / (W * H)) < 1e-3,
              f"saturated share {sa['saturated_share']:.4f} = the patch's {PATCH[2] * PATCH[3] / (W * H):.4f}")
        check(sa["klt_survival_10"] >= 0.9 and sb["klt_survival_10"] >= 0.9,
              f"KLT survival after 10 frames on a pure shift: {sa['klt_survival_10']:.3f}, {sb['klt_survival_10']:.3f}")
        check(sa["klt_fb_error_median_px"] < 0.1, f"median forward-backward error {sa['klt_fb_error_median_px']:.4f} px")
        check(sc["klt_survival_10"] < 0.5, f"a new texture every frame loses the tracks: survival {sc['klt_survival_10']:.3f}")
        check(sa["corners_vins"] > 10, f"corners per frame {sa['corners_vins']:.1f}")

        missing = os.path.join(tmp, "does_not_exist")
        rc, _, err = run_process("--real", a, "--sim", missing)
        check(rc == 1 and missing in err, f"missing folder: rc {rc}, message names it: {err.strip()[-200:]}")
        broken = os.path.join(tmp, "broken")
        shutil.rmtree(broken, ignore_errors=True)
        shutil.copytree(b, broken)
        os.remove(os.path.join(broken, "mav0", "cam0", "data.csv"))
        rc, _, err = run("--real", a, "--sim", broken)
        csv = os.path.join(broken, "mav0", "cam0", "data.csv")
        check(rc == 1 and csv in err, f"missing data.csv: rc {rc}, message names it: {err.strip()[-200:]}")
        shutil.rmtree(broken)
        shutil.copytree(b, broken)
        bad = os.path.join(broken, "mav0", "cam0", "data", sorted(os.listdir(os.path.join(broken, "mav0", "cam0", "data")))[3])
        with open(bad, "wb") as f:
            f.write(b"not a png")
        rc, _, err = run("--real", broken, "--sim", a)
        check(rc == 1 and bad in err, f"unreadable image: rc {rc}, message names it: {err.strip()[-200:]}")
    finally:
        if not args.scratch:
            shutil.rmtree(tmp, ignore_errors=True)
    print(f"{len(FAILURES)} failure(s)")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
