#!/usr/bin/env bash
# Runs the README's rosrun and roslaunch lines exactly as written (from the README itself), each against its own
# roscore, and passes when each node is up (the master lists it as the publisher of /forecast) within 60 s. Argument: the devel space to
# source (default: the README's, scripts/common.sh's DEVEL); ctest passes catkin's and runs it with the rostests
# (label ros). A failure prints the node's output.
set -o pipefail  # no -u: catkin's setup.bash reads unset variables
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$ROOT"
source scripts/common.sh
source "${1:-$DEVEL}/setup.bash"
fail=0
advertised() {  # the node is up once the master lists it as the publisher of /forecast
  /usr/bin/python3 - <<'PY' 2>/dev/null
import sys, rosgraph
pubs, _, _ = rosgraph.Master('/readme_commands').getSystemState()
sys.exit(0 if any(t == '/forecast' and '/forecast_node' in nodes for t, nodes in pubs) else 1)
PY
}
run_line() {  # the README's command line, without its trailing comment
  local line="$1" port=$((20000 + RANDOM % 20000)) log
  log="$(mktemp)"
  export ROS_MASTER_URI="http://localhost:$port"
  roscore -p "$port" >/dev/null 2>&1 &
  local core=$!
  for _ in $(seq 100); do
    /usr/bin/python3 -c "import rosgraph, sys; sys.exit(0 if rosgraph.is_master_online() else 1)" 2>/dev/null && break
    sleep 0.2
  done
  bash -c "exec $line" >"$log" 2>&1 &  # rosrun execs the node; roslaunch stops its nodes on SIGINT
  local node=$!
  local ok=0
  for _ in $(seq 120); do
    advertised && { ok=1; break; }
    kill -0 "$node" 2>/dev/null || break
    sleep 0.5
  done
  kill -INT "$node" 2>/dev/null
  for _ in $(seq 20); do kill -0 "$node" 2>/dev/null || break; sleep 0.5; done
  kill -KILL "$node" 2>/dev/null
  kill -INT "$core" 2>/dev/null; wait "$core" 2>/dev/null
  if [ $ok = 1 ]; then echo "ok: $line"; else echo "FAILED: $line"; cat "$log"; fail=1; fi
  rm -f "$log"
}
for cmd in "rosrun lava_forecast forecast_node" "roslaunch lava_forecast forecast.launch"; do
  line="$(grep -m1 "^$cmd" README.md | sed 's/ *#.*$//')"
  [ -n "$line" ] || { echo "FAILED: the README has no line starting with '$cmd'"; fail=1; continue; }
  run_line "$line"
done
exit $fail
