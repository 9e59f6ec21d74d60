#!/usr/bin/env bash
# Plays a bag into supervins_node with RViz open on a virtual display (Xvfb) and saves a screenshot
# near the end: the picture in docs/ros.md. Everything it starts (Xvfb, roscore at a free port,
# roslaunch, rosbag play) is stopped on exit.
#   scripts/ros_rviz_screenshot.sh BUILD BAG CONFIG OUT.png [launch args...]
# e.g. scripts/ros_rviz_screenshot.sh build seq.bag config/sim_stereo_imu.yaml docs/images/rviz.png calibration:=$PWD/seq.bag
set -euo pipefail
BUILD=$(realpath "$1"); BAG=$(realpath "$2"); CONFIG=$(realpath "$3"); OUT=$(realpath -m "$4"); shift 4
for tool in Xvfb scrot roscore roslaunch rosbag rviz; do
  command -v "$tool" >/dev/null || { echo "ros_rviz_screenshot: $tool is not installed" >&2; exit 1; }
done
WORK=$(mktemp -d)
PORT=$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
DISPLAY_NUMBER=$((100 + PORT % 100))
export DISPLAY=:$DISPLAY_NUMBER ROS_MASTER_URI=http://127.0.0.1:$PORT ROS_IP=127.0.0.1 ROS_HOME=$WORK/ros
export ROS_PACKAGE_PATH=$BUILD/ros:${ROS_PACKAGE_PATH:-} LIBGL_ALWAYS_SOFTWARE=1
pids=()
cleanup() { for pid in "${pids[@]}"; do kill -INT -- "-$pid" 2>/dev/null || true; done; sleep 2;
            for pid in "${pids[@]}"; do kill -KILL -- "-$pid" 2>/dev/null || true; done; rm -rf "$WORK"; }
trap cleanup EXIT
setsid Xvfb "$DISPLAY" -screen 0 1280x800x24 >"$WORK/xvfb.log" 2>&1 & pids+=($!)
setsid roscore -p "$PORT" >"$WORK/roscore.log" 2>&1 & pids+=($!)
sleep 5
setsid roslaunch --wait supervins supervins.launch config:="$CONFIG" rviz:=true "$@" >"$WORK/launch.log" 2>&1 & pids+=($!)
sleep 15  # the node and RViz start
DURATION=$(rosbag info -y -k duration "$BAG")
rosbag play -q "$BAG" >"$WORK/play.log" 2>&1 & PLAY=$!
sleep "$(/usr/bin/python3 -c "print(max(1.0, float('$DURATION') - 1.0))")"
mkdir -p "$(dirname "$OUT")"
scrot -o "$OUT"
wait "$PLAY" || true
echo "ros_rviz_screenshot: wrote $OUT"
grep -h "supervins_node:" "$WORK/launch.log" | tail -2 || true
