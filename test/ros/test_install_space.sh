#!/usr/bin/env bash
# Installs the package into a temporary prefix (the install() rules of cmake/ros.cmake) and checks that a user
# of that install space alone gets the node, its default DEM, the launch files and the messages: rosrun starts
# the installed node, which finds the bundled DEM in the installed share folder (no source tree path).
# Argument: the build folder (ctest passes catkin's).
set -o pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BUILD="${1:?usage: test_install_space.sh BUILD_DIR}"
PREFIX="$(mktemp -d)"
trap 'rm -rf "$PREFIX"' EXIT
cmake --install "$BUILD" --prefix "$PREFIX" >"$PREFIX.log" 2>&1 || { cat "$PREFIX.log"; rm -f "$PREFIX.log"; exit 1; }
rm -f "$PREFIX.log"
fail=0
for f in lib/lava_forecast/forecast_node lib/lava_forecast/lava_sim lib/lava_forecast/vent_observer.py \
         share/lava_forecast/package.xml share/lava_forecast/launch/forecast.launch \
         share/lava_forecast/config/forecast_node.yaml share/lava_forecast/msg/VentObservation.msg \
         share/lava_forecast/data/mount_st_helens_1980_30m/mount_st_helens_30m_crop_nodata_free.tif; do
  [ -e "$PREFIX/$f" ] || { echo "FAILED: the install space has no $f"; fail=1; }
done
# Only the install space: rosrun and rospack search these paths, and the node runs from a folder outside the
# source tree, so nothing but the installed share folder can give it its DEM.
export CMAKE_PREFIX_PATH="$PREFIX" ROS_PACKAGE_PATH="$PREFIX/share"
[ "$(rospack find lava_forecast)" = "$PREFIX/share/lava_forecast" ] || { echo "FAILED: rospack find lava_forecast gives '$(rospack find lava_forecast)'"; fail=1; }
cd "$PREFIX"
source "$ROOT/test/ros/node_up.sh"
run_line "rosrun lava_forecast forecast_node _backend:=cpu _horizon:=600"
exit $fail
