# Sourced by the tests that start the node as a user would: run_line LINE starts LINE against its own roscore
# (start_core) and passes when the node is up (the master lists it as the publisher of /forecast) within 60 s;
# a failure prints the node's output and sets fail=1.
fail=0
advertised() {  # the node is up once the master lists it as the publisher of /forecast
  /usr/bin/python3 - <<'PY' 2>/dev/null
import sys, rosgraph
pubs, _, _ = rosgraph.Master('/readme_commands').getSystemState()
sys.exit(0 if any(t == '/forecast' and '/forecast_node' in nodes for t, nodes in pubs) else 1)
PY
}
start_core() {  # a roscore of its own into $core and ROS_MASTER_URI; returns non-zero if none came up
  local port
  for _ in 1 2 3; do
    # Below the kernel's ephemeral range (32768 and up here), where an outgoing connection's local port could
    # already hold the one drawn; a port that is taken anyway leaves the master down, and another is drawn.
    port=$((20000 + RANDOM % 12000))
    export ROS_MASTER_URI="http://localhost:$port"
    roscore -p "$port" >/dev/null 2>&1 &
    core=$!
    for _ in $(seq 100); do
      timeout 5 /usr/bin/python3 -c "import rosgraph, sys; sys.exit(0 if rosgraph.is_master_online() else 1)" \
        2>/dev/null && return 0
      kill -0 "$core" 2>/dev/null || break
      sleep 0.2
    done
    kill -INT "$core" 2>/dev/null; wait "$core" 2>/dev/null
  done
  return 1
}
run_line() {  # the README's command line, without its trailing comment
  local line="$1" log core
  start_core || { echo "FAILED: $line: no roscore came up on three ports"; fail=1; return; }
  log="$(mktemp)"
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
