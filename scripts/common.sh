# Shared by the project's scripts: environment and the one build command. Source it, don't run it.
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="$ROOT/build/release"
# catkin's devel space sits beside the build folder, not in it: rosrun skips every path under <package>/build/.
DEVEL="$ROOT/devel"
# Debian's ROS tools need Debian's python3 (a pyenv python3 lacks catkin_pkg), and ROS must find this host.
export PATH="/usr/bin:/bin:/usr/sbin:/sbin:$PATH"
export ROS_HOSTNAME="${ROS_HOSTNAME:-localhost}"
export ROS_HOME="$ROOT/build/ros_home"
export XDG_CACHE_HOME="$ROOT/build/cache"

lava_build() {
  bash "$ROOT/scripts/setup-deps"
  # catkin caches the Python path at the first configure: the folder must exist before it.
  mkdir -p "$BUILD" "$DEVEL/lib/python3/dist-packages" "$ROS_HOME" "$XDG_CACHE_HOME"
  if ! grep -qx "CATKIN_DEVEL_PREFIX:PATH=$DEVEL" "$BUILD/CMakeCache.txt" 2>/dev/null; then
    cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DPYTHON_EXECUTABLE=/usr/bin/python3 \
      -DCATKIN_ENABLE_TESTING=ON -DCATKIN_DEVEL_PREFIX="$DEVEL" >"$BUILD/configure.log" 2>&1 \
      || { cat "$BUILD/configure.log"; return 1; }
  fi
  cmake --build "$BUILD" -j"$(nproc)" "$@"
}

# Path of a built program: catkin puts executables in the devel space, a plain CMake build in the build folder.
lava_bin() {
  if [ -x "$DEVEL/lib/lava_forecast/$1" ]; then echo "$DEVEL/lib/lava_forecast/$1"; else echo "$BUILD/$1"; fi
}
