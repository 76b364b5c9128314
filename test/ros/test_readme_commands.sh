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
source "$ROOT/test/ros/node_up.sh"
for cmd in "rosrun lava_forecast forecast_node" "roslaunch lava_forecast forecast.launch"; do
  line="$(grep -m1 "^$cmd" README.md | sed 's/ *#.*$//')"
  [ -n "$line" ] || { echo "FAILED: the README has no line starting with '$cmd'"; fail=1; continue; }
  run_line "$line"
done
exit $fail
