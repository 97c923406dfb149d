#!/usr/bin/env bash
# End-to-end test of a1slam_node on a real rosmaster: start roscore on a free loopback port
# with a private ROS_HOME, start the node, play a simulated bag with --clock, record what the
# node publishes, and check the poses against ground truth and the /map message; stop the node
# with SIGINT and check what it saved. Everything started here is stopped on any exit.
# Usage: ros_e2e.sh A1SLAM_CLI A1SLAM_NODE
set -euo pipefail
cli=$1
node=$2
work=$(mktemp -d /tmp/a1slam-ros-e2e.XXXXXX)
pids=()
# Each background process leads its own process group (setsid), so that stopping it stops
# its children too (roscore starts rosmaster and rosout).
cleanup() {
  for pid in "${pids[@]}"; do kill -INT -- "-$pid" 2>/dev/null || true; done
  sleep 1
  for pid in "${pids[@]}"; do kill -KILL -- "-$pid" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT
# `cmd | grep -q` is unreliable under pipefail: grep exits at the first match and cmd may die
# of SIGPIPE, failing the pipeline. Capture the output, then look at it.
subscribed() {
  local info subscribers
  info=$(rostopic info "$1" 2>/dev/null || true)
  subscribers=$(sed -n '/Subscribers/,$p' <<< "$info")
  grep -q -- "$2" <<< "$subscribers"
}
fail() { echo "FAIL: $*"; for f in "$work"/*.log; do echo "--- $f"; tail -20 "$f"; done; exit 1; }
wait_subscribed() {  # topic, subscriber name, what failed
  for _ in $(seq 1 300); do  # generous: CI runs other tests beside this one
    subscribed "$1" "$2" && return 0
    sleep 0.2
  done
  fail "$3"
}
# Published poses (rostopic's CSV) as TUM.
poses_to_tum() {
  awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) col[$i] = i; next }
    { t = $col["field.header.stamp"] / 1e9;
      printf "%.9f %s %s 0 0 0 %s %s\n", t, $col["field.pose.position.x"], $col["field.pose.position.y"],
             $col["field.pose.orientation.z"], $col["field.pose.orientation.w"] }' "$1" > "$2"
}
# APE of a trajectory against ground truth within 2 cm over at least `count` poses.
check_ape() {  # ground truth, estimate, count, what
  "$cli" eval ape "$1" "$2" --json > "$work/ape.json" || fail "eval of $4 failed"
  python3 - "$work/ape.json" "$3" "$4" <<'PY' || fail "$4 too far from ground truth: $(cat "$work/ape.json")"
import json, sys
ape = json.load(open(sys.argv[1]))["translation_m"]
print(f"{sys.argv[3]}: APE rmse {ape['rmse']:.4f} m over {ape['count']} poses")
assert ape["count"] >= int(sys.argv[2]) and ape["rmse"] <= 0.02, ape
PY
}
# Any other failing command: say which, with the logs, instead of exiting silently.
trap 'fail "line $LINENO: $BASH_COMMAND"' ERR

port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
export ROS_MASTER_URI=http://127.0.0.1:$port ROS_IP=127.0.0.1 ROS_HOME=$work/home ROS_LOG_DIR=$work/home/log
mkdir -p "$ROS_HOME"

"$cli" simulate --preset a1_2 --bag -o "$work/sim" > "$work/simulate.log"

setsid roscore -p "$port" > "$work/roscore.log" 2>&1 &
pids+=($!)
for _ in $(seq 1 100); do rostopic list > /dev/null 2>&1 && break; sleep 0.2; done
rostopic list > /dev/null 2>&1 || fail "rosmaster did not start on port $port"
for _ in $(seq 1 20); do rosparam set use_sim_time true 2> "$work/rosparam.log" && break; sleep 0.5; done
[ "$(rosparam get use_sim_time 2>/dev/null)" = "true" ] || fail "could not set use_sim_time"

setsid "$node" _output_dir:="$work/saved" _session_file:="$work/live/session.a1s" _motion/use_imu:=true _map_rate:=2.0 > "$work/node.log" 2>&1 &
node_pid=$!
pids+=($node_pid)
wait_subscribed /slamware_ros_sdk_server_node/scan a1slam "node did not subscribe to the scan topic"
# Records /pose_estimate and one /tf message; waits until subscribed, or the first poses are missed.
record_poses() {  # name
  setsid rostopic echo -p /pose_estimate > "$work/$1.csv" 2> "$work/echo_$1.log" &
  pids+=($!)
  wait_subscribed /pose_estimate rostopic "recorder did not subscribe"
  setsid timeout 120 rostopic echo -n 1 /tf > "$work/tf_$1.txt" 2> "$work/tf_$1.log" &
  pids+=($!)
  wait_subscribed /tf rostopic "tf recorder did not subscribe"
}
record_poses poses
rosbag play --clock -q "$work/sim/run.bag" > "$work/play.log" 2>&1 || fail "rosbag play failed"
sleep 2
# The session as it is, on request, to a file of its own.
rosservice call /a1slam/save_session > "$work/save_session.txt" 2>&1 || fail "save_session failed: $(cat "$work/save_session.txt")"
grep -q "success: True" "$work/save_session.txt" || fail "save_session: $(cat "$work/save_session.txt")"
[ "$(head -c 8 "$work/live/session.a1s")" = "A1SLAMSN" ] || fail "no session at ~session_file"

map_frame=$(timeout 20 rostopic echo -n 1 /map/header/frame_id 2>/dev/null || true)
map_frame=$(sed -n '1s/"//gp' <<< "$map_frame")
map_info=$(timeout 20 rostopic echo -n 1 /map/info 2>/dev/null || true)
[ "$map_frame" = "map" ] || fail "/map frame is '$map_frame', expected map"
width=$(awk '/^width:/ {print $2}' <<< "$map_info")
height=$(awk '/^height:/ {print $2}' <<< "$map_info")
resolution=$(awk '/^resolution:/ {print $2}' <<< "$map_info")
python3 - "$width" "$height" "$resolution" <<'PY' || fail "/map has the wrong size: $width x $height at $resolution"
import sys
w, h, r = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
# The 5 m room must fit, and the map should not be much larger than room plus margins.
assert abs(r - 0.05) < 1e-6, r
assert 5.0 <= w * r <= 25.0 and 5.0 <= h * r <= 25.0, (w, h, r)
PY

# REP 105 without odometry: the node publishes map -> base_link.
map_to_base() {  # name
  grep -q 'frame_id: "map"' "$work/tf_$1.txt" && grep -q 'child_frame_id: "base_link"' "$work/tf_$1.txt" ||
    fail "no map -> base_link transform on /tf: $(cat "$work/tf_$1.txt")"
}
map_to_base poses
poses_to_tum "$work/poses.csv" "$work/poses.tum"
count=$(wc -l < "$work/poses.tum")
[ "$count" -ge 140 ] || fail "only $count poses published for 144 scans"
check_ape "$work/sim/ground_truth.tum" "$work/poses.tum" 140 "published poses"

kill -INT "$node_pid"
for _ in $(seq 1 100); do kill -0 "$node_pid" 2>/dev/null || break; sleep 0.1; done
kill -0 "$node_pid" 2>/dev/null && fail "node did not exit on SIGINT"
for f in trajectory.tum online.tum graph.g2o stats.json map.pgm map.yaml report.html session.a1s; do
  [ -s "$work/saved/$f" ] || fail "node did not save $f on SIGINT"
done
# The node's map serves to localize in: the simulated run's scans, searched for from an unknown
# start, in the session the node saved.
"$cli" localize "$work/sim/scans.log" --session "$work/saved/session.a1s" -o "$work/localized" > "$work/localize.log" 2>&1 ||
  fail "localize in the node's session failed: $(cat "$work/localize.log")"
check_ape "$work/sim/ground_truth.tum" "$work/localized/trajectory.tum" 140 "localized in the node's session"

# The node in localization mode, in that session: another run's bag, its start given on
# /initialpose (as RViz's "2D Pose Estimate" gives it), in the map's frame: where the ground
# truth puts it relative to the mapped run's first pose.
"$cli" simulate --preset a1_3 --bag -o "$work/sim3" > "$work/simulate3.log"
start=$(python3 - "$work/sim/ground_truth.tum" "$work/saved/trajectory.tum" "$work/sim3/ground_truth.tum" <<'PY'
import math, sys
def first(path):
    t, x, y, z, qx, qy, qz, qw = map(float, open(path).readline().split())
    return x, y, 2 * math.atan2(qz, qw)
def compose(a, b):
    c, s = math.cos(a[2]), math.sin(a[2])
    return a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2]
def inverse(a):
    c, s = math.cos(a[2]), math.sin(a[2])
    return -c * a[0] - s * a[1], s * a[0] - c * a[1], -a[2]
world_map = compose(first(sys.argv[1]), inverse(first(sys.argv[2])))
x, y, th = compose(inverse(world_map), first(sys.argv[3]))
print(f"{{header: {{frame_id: map}}, pose: {{pose: {{position: {{x: {x}, y: {y}}}, "
      f"orientation: {{z: {math.sin(th / 2)}, w: {math.cos(th / 2)}}}}}}}}}")
PY
)
setsid "$node" _mode:=localization _session_file:="$work/saved/session.a1s" _output_dir:="$work/loc" > "$work/node_loc.log" 2>&1 &
loc_pid=$!
pids+=($loc_pid)
wait_subscribed /slamware_ros_sdk_server_node/scan a1slam "localization node did not subscribe to the scan topic"
wait_subscribed /initialpose a1slam "localization node did not subscribe to /initialpose"
rostopic pub -1 /initialpose geometry_msgs/PoseWithCovarianceStamped "$start" > "$work/initialpose.log" 2>&1 ||
  fail "could not publish /initialpose"
# (the node's log is buffered: whether it took the pose shows in its statistics below)
record_poses localized
rosbag play --clock -q "$work/sim3/run.bag" > "$work/play3.log" 2>&1 || fail "rosbag play failed"
sleep 2
map_frame=$(timeout 20 rostopic echo -n 1 /map/header/frame_id 2>/dev/null || true)
[ "$(sed -n '1s/"//gp' <<< "$map_frame")" = "map" ] || fail "no /map in localization mode"
rosservice call /a1slam/save > "$work/save_loc.txt" 2>&1 || fail "save failed: $(cat "$work/save_loc.txt")"
grep -q "success: True" "$work/save_loc.txt" || fail "save: $(cat "$work/save_loc.txt")"
map_to_base localized
poses_to_tum "$work/localized.csv" "$work/localized.tum"
# Nine in ten of its 224 scans: rostopic echo, the recorder, drops a few when the machine is
# busy (216 once, in a full ctest beside a build).
check_ape "$work/sim3/ground_truth.tum" "$work/localized.tum" 200 "localization mode"
python3 - "$work/loc/stats.json" <<'PY' || fail "localization stats: $(cat "$work/loc/stats.json")"
import json, sys
s = json.load(open(sys.argv[1]))
print(f"localization mode: {s['scans']['tracked']} of {s['scans']['total']} tracked, {s['searches']} searches")
# Started from /initialpose: tracked from the first scan, no whole-map search.
assert s["searches"] == 0 and s["scans"]["lost"] == 0, s["scans"]
assert s["scans"]["tracked"] >= 0.99 * s["scans"]["total"], s["scans"]
PY
echo "1 passed, 0 failed"
