#!/usr/bin/env bash
# The main job: set up .venv, run the virtual rig (ROS 2 node `sim`, the built-in CM gearbox) in real
# time for a 12 s scripted session (config/scenarios/demo.yaml: run-up, load step, a cracked tooth, run-up),
# record everything it publishes to out/run.mcap, then draw the report of that recording to out/report/.
# DDS runs inside a loopback-only network namespace. Extra arguments go to the node, e.g.
#   bash scripts/run.sh -p sample_rate_hz:=100000.0 -p duration_s:=30.0
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/setup_env.sh
export AMENT_PREFIX_PATH="$PWD/.venv"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( $$ % 101 + 1 ))}"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
if [ -x ../shared/bin/loopback-only ]; then
  ns=(../shared/bin/loopback-only)
else
  if [ "$(id -u)" -eq 0 ]; then ns=(unshare -n); else ns=(unshare -rn); fi
  ns+=(bash -c 'ip link set lo up && exec "$@"' loopback-only)
fi

mkdir -p out
rm -f out/run.mcap
echo "gear_rig: running the rig in real time (12 s), recording to out/run.mcap ..." >&2
"${ns[@]}" .venv/bin/gear-rig sim --ros-args -p scenario:=config/scenarios/demo.yaml -p duration_s:=12.0 \
  -p record:=out/run.mcap "$@"
.venv/bin/gear-rig report out/run.mcap --plot out/report
echo "gear_rig: recording out/run.mcap, figures in out/report/" >&2
