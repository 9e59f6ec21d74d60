#!/usr/bin/python3
"""Slow-drift diagnostics of one run against the simulator's ground truth (issue 21).

Given the ground truth (EuRoC state_groundtruth_estimate0/data.csv: pose, velocity and the
simulator's true IMU biases), the run's TUM trajectory and its `supervins run --states` CSV,
prints one JSON object with:

  - ate_posyaw_m: ATE RMSE after a 4-DoF (x, y, z, yaw) alignment over the whole run;
  - yaw_drift_deg: heading error over time after aligning on the first `--anchor-s` seconds of
    the run only (so that drift shows as growth), at its end and its largest;
  - pos_drift_m: the position error with that same anchored alignment, at the end and largest;
  - scale: the Sim(3) scale of the whole run, and the path-length ratio per 10 s segment;
  - bias errors: RMSE and end value of |ba_est - ba_true| and |bg_est - bg_true|.

With --plot PNG, also draws yaw error, position error and bias errors over time (OpenCV).

  /usr/bin/python3 bench/drift_analysis.py --gt SEQ/mav0/state_groundtruth_estimate0/data.csv \\
      --est run.tum --states run.states.csv [--plot drift.png --label NAME]
"""
import argparse
import json
import sys

import numpy as np


def quat_to_rot(qw, qx, qy, qz):
    n = np.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    qw, qx, qy, qz = qw / n, qx / n, qy / n, qz / n
    return np.stack([
        np.stack([1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)], -1),
        np.stack([2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)], -1),
        np.stack([2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)], -1),
    ], -2)


def load_gt(path):
    rows = np.loadtxt(path, delimiter=",", comments="#")
    t = rows[:, 0] * 1e-9
    return {"t": t, "p": rows[:, 1:4], "R": quat_to_rot(rows[:, 4], rows[:, 5], rows[:, 6], rows[:, 7]),
            "bg": rows[:, 11:14], "ba": rows[:, 14:17]}


def load_tum(path):
    rows = np.loadtxt(path, comments="#")
    return {"t": rows[:, 0], "p": rows[:, 1:4], "R": quat_to_rot(rows[:, 7], rows[:, 4], rows[:, 5], rows[:, 6])}


def load_states(path):
    t, ba, bg = [], [], []
    with open(path) as f:
        for line in f:
            if line.startswith("#"):
                continue
            c = line.strip().split(",")
            t.append(float(c[0]))
            ba.append([float(x) for x in c[6:9]])
            bg.append([float(x) for x in c[9:12]])
    return np.array(t), np.array(ba), np.array(bg)


def associate(t_est, t_gt, max_dt=0.02):
    idx = np.clip(np.searchsorted(t_gt, t_est), 1, len(t_gt) - 1)
    left = t_est - t_gt[idx - 1] < t_gt[idx] - t_est
    idx = np.where(left, idx - 1, idx)
    ok = np.abs(t_gt[idx] - t_est) <= max_dt
    return idx, ok


def rot_z(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def align_posyaw(p_est, p_gt):
    """yaw, t minimising sum |Rz(yaw) p_est + t - p_gt|^2."""
    me, mg = p_est.mean(0), p_gt.mean(0)
    a, b = p_est - me, p_gt - mg
    yaw = np.arctan2(np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]), np.sum(a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]))
    R = rot_z(yaw)
    return R, mg - R @ me


def sim3_scale(p_est, p_gt):
    a, b = p_est - p_est.mean(0), p_gt - p_gt.mean(0)
    U, S, Vt = np.linalg.svd(b.T @ a / len(a))
    D = np.eye(3)
    if np.linalg.det(U) * np.linalg.det(Vt) < 0:
        D[2, 2] = -1
    return np.trace(np.diag(S) @ D) / (np.sum(a * a) / len(a))


def yaw_of(R):
    return np.degrees(np.arctan2(R[..., 1, 0], R[..., 0, 0]))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gt", required=True)
    ap.add_argument("--est", required=True)
    ap.add_argument("--states", help="supervins run --states CSV (bias errors)")
    ap.add_argument("--anchor-s", type=float, default=5.0, help="seconds of the run the drift alignment uses")
    ap.add_argument("--plot", help="write a PNG of the errors over time")
    ap.add_argument("--label", default="")
    args = ap.parse_args()

    gt, est = load_gt(args.gt), load_tum(args.est)
    idx, ok = associate(est["t"], gt["t"])
    if ok.sum() < 10:
        sys.exit(f"{args.est}: fewer than 10 poses match the ground truth in time")
    t = est["t"][ok]
    pe, Re = est["p"][ok], est["R"][ok]
    pg, Rg = gt["p"][idx[ok]], gt["R"][idx[ok]]
    out = {"label": args.label, "poses": int(ok.sum())}

    R, tr = align_posyaw(pe, pg)
    err = (pe @ R.T + tr) - pg
    out["ate_posyaw_m"] = float(np.sqrt(np.mean(np.sum(err * err, 1))))
    out["sim3_scale"] = float(sim3_scale(pe, pg))

    # Drift: align on the first anchor seconds only, then follow the error. The flight may
    # hover there, so the yaw comes from the orientations (their mean heading difference) and
    # the translation from the positions, not from a fit of the positions alone.
    anchor = t - t[0] <= args.anchor_s
    heading = np.radians(yaw_of(np.einsum("nij,nkj->nik", Rg[anchor], Re[anchor])))  # Rg Re^T
    Ra = rot_z(np.arctan2(np.mean(np.sin(heading)), np.mean(np.cos(heading))))
    ta = np.mean(pg[anchor] - pe[anchor] @ Ra.T, axis=0)
    pos_err = np.linalg.norm((pe @ Ra.T + ta) - pg, axis=1)
    R_world_err = np.einsum("ij,njk,nlk->nil", Ra, Re, Rg)  # Ra Re Rg^T
    yaw_err = yaw_of(R_world_err)
    yaw_err = (yaw_err + 180) % 360 - 180
    out["yaw_drift_deg_end"] = float(yaw_err[-1])
    out["yaw_drift_deg_max_abs"] = float(np.max(np.abs(yaw_err)))
    out["pos_drift_m_end"] = float(pos_err[-1])
    out["pos_drift_m_max"] = float(np.max(pos_err))
    # Scale per 10 s segment: estimated path length over true path length.
    seg = []
    t0 = t[0]
    while t0 + 10 <= t[-1] + 1e-9:
        m = (t >= t0) & (t < t0 + 10)
        le = np.sum(np.linalg.norm(np.diff(pe[m], axis=0), axis=1))
        lg = np.sum(np.linalg.norm(np.diff(pg[m], axis=0), axis=1))
        seg.append(round(float(le / lg), 4) if lg > 0.1 else None)
        t0 += 10
    out["path_length_ratio_per_10s"] = seg

    bias = None
    if args.states:
        ts, ba, bg = load_states(args.states)
        j, okj = associate(ts, gt["t"])
        ts, ba, bg, j = ts[okj], ba[okj], bg[okj], j[okj]
        dba = np.linalg.norm(ba - gt["ba"][j], axis=1)
        dbg = np.linalg.norm(bg - gt["bg"][j], axis=1)
        late = ts - ts[0] > 10.0  # after convergence
        out["accel_bias_err_rmse_after_10s"] = float(np.sqrt(np.mean(dba[late] ** 2))) if late.any() else None
        out["gyro_bias_err_rmse_after_10s_deg_s"] = float(np.degrees(np.sqrt(np.mean(dbg[late] ** 2)))) if late.any() else None
        out["accel_bias_err_end"] = float(dba[-1])
        out["gyro_bias_err_end_deg_s"] = float(np.degrees(dbg[-1]))
        bias = (ts, dba, np.degrees(dbg))

    print(json.dumps(out))
    if args.plot:
        series = [("yaw error [deg]", t - t[0], yaw_err), ("position error [m]", t - t[0], pos_err)]
        if bias:
            series += [("|ba - ba_true| [m/s^2]", bias[0] - t[0], bias[1]),
                       ("|bg - bg_true| [deg/s]", bias[0] - t[0], bias[2])]
        draw_plots(args.plot, f"{args.label} (aligned on the first {args.anchor_s:g} s)", series)


def draw_plots(path, title, series, width=760, row=150):
    """Stacked line plots with OpenCV (Debian's python3 here has no matplotlib)."""
    import cv2
    img = np.full((30 + row * len(series), width, 3), 255, np.uint8)
    cv2.putText(img, title, (10, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    x0, x1 = 70, width - 15
    tmax = max(float(np.max(x)) for _, x, _ in series)
    for k, (name, x, y) in enumerate(series):
        top, bottom = 30 + k * row + 20, 30 + (k + 1) * row - 20
        lo, hi = min(0.0, float(np.min(y))), max(0.0, float(np.max(y)))
        hi = hi if hi > lo else lo + 1.0
        cv2.rectangle(img, (x0, top), (x1, bottom), (180, 180, 180), 1)
        py = lambda v: int(round(bottom - (v - lo) / (hi - lo) * (bottom - top)))
        if lo < 0.0 < hi:
            cv2.line(img, (x0, py(0.0)), (x1, py(0.0)), (210, 210, 210), 1)
        pts = np.stack([x0 + x / tmax * (x1 - x0), [py(v) for v in y]], 1).astype(np.int32)
        cv2.polylines(img, [pts], False, (200, 80, 0), 1, cv2.LINE_AA)
        for v in (lo, hi):
            cv2.putText(img, f"{v:.3g}", (5, py(v) + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.35, (0, 0, 0), 1, cv2.LINE_AA)
        cv2.putText(img, name, (x0 + 5, top - 5), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, f"0 .. {tmax:.0f} s", (x1 - 80, img.shape[0] - 5), cv2.FONT_HERSHEY_SIMPLEX, 0.35, (0, 0, 0), 1,
                cv2.LINE_AA)
    cv2.imwrite(path, img)

if __name__ == "__main__":
    main()
