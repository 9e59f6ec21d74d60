#!/usr/bin/python3
"""supervins_node end to end (issue 16): its own roscore on 127.0.0.1 at a free port, the node
started with `roslaunch supervins supervins.launch`, a simulated sequence converted to a bag and
played into it with `rosbag play` at 1x and 5x, the odometry topic recorded with `rosbag record`.
Checks the recorded trajectory's ATE against the ground truth and against the offline run of the
same bag, and that under overload (5x) the node drops frames instead of queueing them: bounded
frames waiting, no IMU lost, peak memory close to the 1x run's.

Run by ctest (tests/bag/CMakeLists.txt); exits 77 (skipped) when roscore, roslaunch or rosbag is
not installed, with a message saying which.
"""

import argparse
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time

SKIP = 77


def free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run(cmd, env=None, check=True, timeout=600):
    r = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=timeout)
    if check and r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {r.returncode}:\n{r.stdout}")
    return r.stdout


def start(cmd, env, log_path):
    log = open(log_path, "w")
    # Its own process group, so that stopping it stops its children (roslaunch's node, roscore's
    # rosmaster and rosout) and nothing else.
    return subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)


def stop(process, sig=signal.SIGINT, timeout=30):
    if process.poll() is not None:
        return process.returncode
    os.killpg(process.pid, sig)
    try:
        return process.wait(timeout)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        return process.wait()


def wait_for(predicate, timeout, what):
    end = time.time() + timeout
    while time.time() < end:
        if predicate():
            return
        time.sleep(0.3)
    raise RuntimeError(f"timed out after {timeout} s waiting for {what}")


def topics(env):
    r = subprocess.run(["rostopic", "list"], env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    return r.stdout.split() if r.returncode == 0 else []


def subscribers(env, topic):
    r = subprocess.run(["rostopic", "info", topic], env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                       text=True)
    return r.stdout.split("Subscribers:", 1)[-1] if r.returncode == 0 else ""


def ate_rmse(supervins, gt, est):
    out = run([supervins, "eval", "--gt", gt, "--est", est])
    m = re.search(r"ATE \((\d+) poses\)\n\s+translation \[m\]\s+([0-9.eE+-]+)", out)
    if not m:
        raise RuntimeError(f"no ATE in:\n{out}")
    return float(m.group(2)), int(m.group(1))


def odometry_to_tum(bag_path, tum_path):
    import rosbag  # Debian's python3-rosbag

    lines = []
    with rosbag.Bag(bag_path) as bag:
        for _, msg, _ in bag.read_messages(topics=["/vins_estimator/odometry"]):
            p = msg.pose.pose.position
            q = msg.pose.pose.orientation
            t = msg.header.stamp
            lines.append(f"{t.secs}.{t.nsecs:09d} {p.x!r} {p.y!r} {p.z!r} {q.x!r} {q.y!r} {q.z!r} {q.w!r}\n")
    with open(tum_path, "w") as f:
        f.writelines(lines)
    return len(lines)


def play_into_node(args, env, bag, config, rate, out):
    """One node session: launch, record, play at `rate`, stop. Returns (stats, recorded poses)."""
    os.makedirs(out, exist_ok=True)
    stats_path = os.path.join(out, "stats.json")
    node = start(["roslaunch", "--wait", "supervins", "supervins.launch", f"config:={config}", f"calibration:={bag}",
                  f"output_tum:={os.path.join(out, 'node.tum')}", f"stats:={stats_path}"],
                 env, os.path.join(out, "roslaunch.log"))
    recorder = None
    try:
        wait_for(lambda: "/vins_estimator/odometry" in topics(env) or node.poll() is not None, 60,
                 "supervins_node to advertise /vins_estimator/odometry")
        if node.poll() is not None:
            raise RuntimeError(f"roslaunch exited {node.returncode}:\n{open(os.path.join(out, 'roslaunch.log')).read()}")
        recorded = os.path.join(out, "odometry.bag")
        recorder = start(["rosbag", "record", "-O", recorded, "/vins_estimator/odometry"], env,
                         os.path.join(out, "record.log"))
        # The recorder must be subscribed before the first message is played (its log is buffered:
        # ask the master).
        wait_for(lambda: "/record_" in subscribers(env, "/vins_estimator/odometry"), 30, "rosbag record to subscribe")
        time.sleep(1.0)
        start_time = time.time()
        run(["rosbag", "play", "-q", "-r", str(rate), bag], env=env)
        print(f"played {bag} at {rate}x in {time.time() - start_time:.1f} s")
        time.sleep(3.0)  # the frames still queued
    finally:
        if recorder is not None:
            stop(recorder)
        code = stop(node)
    log = open(os.path.join(out, "roslaunch.log")).read()
    summary = [line for line in log.splitlines() if line.startswith("supervins_node: ") and "IMU samples" in line]
    print(summary[-1] if summary else log[-3000:])
    if code not in (0, -signal.SIGINT) or not os.path.exists(stats_path):
        raise RuntimeError(f"the node did not finish cleanly (exit {code}):\n{log[-5000:]}")
    stats = json.load(open(stats_path))
    tum = os.path.join(out, "recorded.tum")
    poses = odometry_to_tum(os.path.join(out, "odometry.bag"), tum)
    return stats, tum, poses


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--supervins", required=True)
    parser.add_argument("--package-path", required=True, help="folder holding the supervins ROS package")
    parser.add_argument("--source-dir", required=True)
    parser.add_argument("--scratch", required=True)
    args = parser.parse_args()

    missing = [tool for tool in ("roscore", "roslaunch", "rosbag", "rostopic") if shutil.which(tool) is None]
    if missing:
        print(f"SKIPPED: {', '.join(missing)} not installed (Debian: ros-core; scripts/install_deps.sh)")
        return SKIP

    shutil.rmtree(args.scratch, ignore_errors=True)
    os.makedirs(args.scratch)
    port = free_port()
    env = dict(os.environ)
    env.update({
        "ROS_MASTER_URI": f"http://127.0.0.1:{port}",
        "ROS_IP": "127.0.0.1",
        "ROS_HOME": os.path.join(args.scratch, "ros_home"),
        "ROS_LOG_DIR": os.path.join(args.scratch, "ros_log"),
        "ROS_PACKAGE_PATH": args.package_path + ":" + env.get("ROS_PACKAGE_PATH", ""),
    })
    env.pop("ROS_HOSTNAME", None)

    # A 10 s simulated stereo sequence at half EuRoC resolution, as a bag with its calibration.
    seq = os.path.join(args.scratch, "seq")
    sim_yaml = os.path.join(args.scratch, "sim.yaml")
    with open(sim_yaml, "w") as f:
        f.write("preset: normal\nrig:\n"
                "  cam0: {resolution: [376, 240], intrinsics: [229.327, 228.648, 183.3575, 123.9375]}\n"
                "  cam1: {resolution: [376, 240], intrinsics: [228.7935, 228.067, 189.7495, 127.369]}\n")
    run([args.supervins, "sim", "--config", sim_yaml, "--duration", "10", "--seed", "3", "--out", seq])
    bag = os.path.join(args.scratch, "seq.bag")
    run([args.supervins, "convert", seq, bag])
    gt = os.path.join(seq, "mav0", "state_groundtruth_estimate0", "data.csv")
    config = os.path.join(args.source_dir, "config", "sim_stereo_imu.yaml")

    offline_tum = os.path.join(args.scratch, "offline.tum")
    run([args.supervins, "run", "--bag", bag, "--config", config, "--progress", "0", "--out", offline_tum])
    offline_ate, offline_poses = ate_rmse(args.supervins, gt, offline_tum)
    print(f"offline run of the bag: ATE {offline_ate:.4f} m over {offline_poses} poses")

    roscore = start(["roscore", "-p", str(port)], env, os.path.join(args.scratch, "roscore.log"))
    failures = []
    try:
        wait_for(lambda: "/rosout" in topics(env), 60, f"roscore on port {port}")
        results = {}
        for rate in (1, 5):
            stats, tum, poses = play_into_node(args, env, bag, config, rate, os.path.join(args.scratch, f"rate{rate}"))
            ate = ate_rmse(args.supervins, gt, tum)[0] if poses >= 3 else float("nan")
            results[rate] = (stats, ate, poses)
            print(f"{rate}x: {poses} odometry messages recorded, ATE {ate:.4f} m; {stats['frames_dropped']} of "
                  f"{stats['frames_queued']} frames dropped; at most {stats['max_frames_waiting']} waiting; "
                  f"peak memory {stats['peak_rss_mb']:.1f} MB")

        s1, ate1, poses1 = results[1]
        if poses1 < 0.3 * 201:
            failures.append(f"1x: only {poses1} odometry messages recorded of 201 frames")
        if not ate1 < max(2.0 * offline_ate, offline_ate + 0.01):
            failures.append(f"1x: ATE {ate1:.4f} m, against {offline_ate:.4f} m offline")
        if not ate1 < 0.05:
            failures.append(f"1x: ATE {ate1:.4f} m against the ground truth")
        for rate, (stats, _, _) in results.items():
            if stats["max_frames_waiting"] > 2:
                failures.append(f"{rate}x: {stats['max_frames_waiting']} frames waited (queue of 2)")
            if stats["imu_overflow"] != 0 or stats["imu_received"] < 1900:
                failures.append(f"{rate}x: IMU lost ({stats['imu_overflow']} overflowed, {stats['imu_received']} "
                                f"received of 2001)")
            if stats["frames_processed"] + stats["frames_dropped"] != stats["frames_queued"]:
                failures.append(f"{rate}x: the frame counts do not add up: {stats}")
        s5 = results[5][0]
        if s5["frames_dropped"] == 0:
            failures.append("5x: no frame dropped: the overload did not happen (a machine >5x faster than real time?)")
        if s5["peak_rss_mb"] > s1["peak_rss_mb"] + 50.0:
            failures.append(f"5x: peak memory {s5['peak_rss_mb']:.1f} MB against {s1['peak_rss_mb']:.1f} MB at 1x")
    finally:
        stop(roscore)

    for f in failures:
        print("FAILED:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
