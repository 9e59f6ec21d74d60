#!/usr/bin/python3
"""Checks of bench/track_accuracy.py on hand-made EuRoC folders with depth (a few seconds).

A textured plane 4 m in front of a 320x240 pinhole camera (f = 400 px, no distortion) that moves
2 cm sideways per frame, so the scene slides 2 px per frame (sub-pixel exact: warpAffine of a
smooth random texture, 1 DN of noise); depth images of 4,000 mm; 16 frames. Checks: with the
true poses the errors are small at every age (median < 0.1 px at age 1 and 10) and the mean
error along the motion is near 0; with poses that claim 2.4 cm per frame (a 20 % wrong motion)
the error grows with age as predicted (0.4 px per frame: median at age 10 within 3-5 px) and the
tracks lag along the motion; `--affine-anchor` refines the true flight's tracks, drops none and
keeps the age-10 median below 0.1 px; with a cam1 11 cm to the right (`--stereo`) the left-right matches
are exact to 0.1 px, and a cam1 pose that claims 13 cm shows as the 2 px it predicts; a folder
without depth and an unreadable image exit 1 naming the path. Exits non-zero on a failure.
"""
import contextlib
import io
import os
import shutil
import subprocess
import sys
import tempfile

import cv2
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import track_accuracy  # noqa: E402

W, H, F, Z, FRAMES = 320, 240, 400.0, 4.0, 16
STEP_M = 0.02  # camera motion per frame: F * STEP_M / Z = 2 px of image motion
FAILURES = []


def check(ok, what):
    print(("ok    " if ok else "FAIL  ") + what)
    if not ok:
        FAILURES.append(what)


BASELINE_M = 0.11  # cam1 sits this far to the right of cam0 (stereo folders): 11 px of disparity


def write_sequence(root, claimed_step_m, claimed_baseline_m=None):
    """cam0 only, or with `claimed_baseline_m` also cam1 (rendered BASELINE_M to the right, its
    depth/data.csv claiming `claimed_baseline_m`)."""
    rng = np.random.default_rng(7)
    texture = cv2.GaussianBlur(rng.uniform(0, 255, (H + 40, W + 120)).astype(np.float32), (0, 0), 2.0)
    texture = cv2.normalize(texture, None, 20, 235, cv2.NORM_MINMAX)
    depth = np.full((H, W), int(Z * 1000), np.uint16)
    cameras = [(0, 0.0, 0.0)] + ([] if claimed_baseline_m is None else [(1, BASELINE_M, claimed_baseline_m)])
    for c, offset_m, claimed_offset_m in cameras:
        cam = os.path.join(root, "mav0", f"cam{c}")
        os.makedirs(os.path.join(cam, "data"))
        os.makedirs(os.path.join(cam, "depth", "data"))
        with open(os.path.join(cam, "sensor.yaml"), "w") as f:
            f.write("%YAML:1.0\nsensor_type: camera\nresolution: [320, 240]\ncamera_model: pinhole\n"
                    f"intrinsics: [{F}, {F}, 160.0, 120.0]\ndistortion_model: radial-tangential\n"
                    "distortion_coefficients: [0.0, 0.0, 0.0, 0.0]\n")
        rows = ["#timestamp [ns],filename,p_WC_x [m],p_WC_y [m],p_WC_z [m],q_WC_w,q_WC_x,q_WC_y,q_WC_z"]
        for k in range(FRAMES):
            t = 1_000_000_000 + k * 50_000_000
            shift = F * (STEP_M * k + offset_m) / Z  # the scene moves left as the camera moves right
            M = np.float32([[1, 0, -(20 + shift)], [0, 1, -20]])
            img = cv2.warpAffine(texture, M, (W, H), flags=cv2.INTER_CUBIC, borderMode=cv2.BORDER_REFLECT)
            img = np.clip(img + rng.normal(0, 1.0, img.shape), 0, 255).round().astype(np.uint8)
            cv2.imwrite(os.path.join(cam, "data", f"{t}.png"), img)
            cv2.imwrite(os.path.join(cam, "depth", "data", f"{t}.png"), depth)
            rows.append(f"{t},{t}.png,{claimed_step_m * k + claimed_offset_m},0,0,1,0,0,0")
        with open(os.path.join(cam, "depth", "data.csv"), "w") as f:
            f.write("\n".join(rows) + "\n")
    return root


def run(seq, *options):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        rc = track_accuracy.main([seq, *options])
    import json
    return rc, (json.loads(out.getvalue()) if rc == 0 else None)


def main():
    scratch = tempfile.mkdtemp(prefix="test_track_accuracy.")
    try:
        rc, good = run(write_sequence(os.path.join(scratch, "true"), STEP_M))
        check(rc == 0 and good["tracks"] > 20, f"true poses: exit 0 with tracks ({rc}, {good and good['tracks']})")
        if good:
            a1, a10 = good["by_age"].get("1"), good["by_age"].get("10")
            check(a1 is not None and a1["median_px"] < 0.1, f"true poses: age-1 median < 0.1 px ({a1 and a1['median_px']:.3f})")
            check(a10 is not None and a10["median_px"] < 0.1, f"true poses: age-10 median < 0.1 px ({a10 and a10['median_px']:.3f})")
            along = good["along_motion"]["mean_px"]
            check(abs(along) < 0.05, f"true poses: mean error along the motion ~0 ({along:.3f} px)")
        # --affine-anchor on the same flight: every track is aligned with its first patch, and
        # on a sliding plane nothing is dropped and the errors stay as small.
        rc, aff = run(os.path.join(scratch, "true"), "--affine-anchor")
        check(rc == 0 and aff and aff["affine_anchor"]["refined"] > 10 * FRAMES,
              f"affine anchor: tracks refined ({rc}, {aff and aff['affine_anchor']})")
        if aff:
            a10 = aff["by_age"].get("10")
            check(a10 is not None and a10["median_px"] < 0.1,
                  f"affine anchor: age-10 median < 0.1 px ({a10 and a10['median_px']:.3f})")
            check(aff["affine_anchor"]["dropped"] == 0, f"affine anchor: nothing dropped ({aff['affine_anchor']})")
        rc, bad = run(write_sequence(os.path.join(scratch, "wrong"), 1.2 * STEP_M))
        check(rc == 0, "wrong poses: exit 0")
        if bad:
            a1, a10 = bad["by_age"].get("1"), bad["by_age"].get("10")
            check(a10 is not None and 3.0 < a10["median_px"] < 5.0,
                  f"wrong poses: age-10 median 3-5 px (0.4 px per frame; {a10 and a10['median_px']:.2f})")
            check(a1 is not None and a10 is not None and a10["median_px"] > 5 * a1["median_px"],
                  "wrong poses: the error grows with age")
            along = bad["along_motion"]["mean_px"]
            check(along < -1.0, f"wrong poses: the tracks lag along the motion ({along:.2f} px)")
        # Stereo: fresh left-right matches against the true cam1 projection, and the cam1 match of
        # each track against its cam0 error; a cam1 pose 2 cm off the rendered one reads as 2 px.
        rc, st = run(write_sequence(os.path.join(scratch, "stereo"), STEP_M, BASELINE_M), "--stereo")
        check(rc == 0 and st["stereo"] is not None, "stereo: exit 0 with left-right matches")
        if st and st["stereo"]:
            check(st["stereo"]["median_px"] < 0.1, f"stereo: median left-right error < 0.1 px ({st['stereo']['median_px']:.3f})")
            check(bool(st["stereo_of_tracks"]), "stereo: the tracks' cam1 matches are scored")
        rc, st = run(write_sequence(os.path.join(scratch, "stereo_wrong"), STEP_M, BASELINE_M + 0.02), "--stereo")
        if st and st["stereo"]:
            u = st["stereo"]["median_u_px"]
            check(1.5 < u < 2.5, f"stereo, cam1 2 cm off: median u error 2 px ({u:.2f})")
        else:
            check(False, f"stereo, cam1 2 cm off: exit 0 ({rc})")
        # Bad input: no depth, then an unreadable image; both exit 1 naming the path.
        nodepth = write_sequence(os.path.join(scratch, "nodepth"), STEP_M)
        shutil.rmtree(os.path.join(nodepth, "mav0", "cam0", "depth"))
        p = subprocess.run([sys.executable, os.path.join(HERE, "track_accuracy.py"), nodepth],
                           capture_output=True, text=True)
        check(p.returncode == 1 and os.path.join("depth", "data.csv") in p.stderr,
              f"no depth: exit 1 naming depth/data.csv ({p.returncode}: {p.stderr.strip()})")
        broken = write_sequence(os.path.join(scratch, "broken"), STEP_M)
        images = sorted(os.listdir(os.path.join(broken, "mav0", "cam0", "data")))
        victim = os.path.join(broken, "mav0", "cam0", "data", images[3])
        with open(victim, "wb") as f:
            f.write(b"not a png")
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            rc = track_accuracy.main([broken])
        check(rc == 1 and victim in err.getvalue(), f"unreadable image: exit 1 naming it ({rc}: {err.getvalue().strip()})")
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    print(f"{len(FAILURES)} failure(s)")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
