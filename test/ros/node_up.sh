# Sourced by the tests that start the node as a user would: run_line LINE starts LINE against its own roscore
# and passes when the node is up (the master lists it as the publisher of /forecast) within 60 s; a failure
# prints the node's output and sets fail=1.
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
