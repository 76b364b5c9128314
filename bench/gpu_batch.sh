#!/usr/bin/env bash
# One complete GPU batch for the device machine, as a plain CMake build (no catkin, no GDAL there).
# Usage (from the repository root, with .gtest/ carried): bench/gpu_batch.sh OUTDIR [lava_bench args]
# .gtest/ is Debian's googletest source tree (cp -r /usr/src/googletest .gtest): the device has no registry.
# STAGES lists what runs, in that order (default: all, as below). Logs go straight to OUTDIR, so a run cut short
# by its time limit still returns what it finished; put the stages that matter most first.
#   tests      the GPU suite without the default scene, or GPU_TEST_FILTER's tests (GPU_TEST_TIMEOUT)
#   scenetest  the default-scene CPU/GPU comparison, an hour of St Helens on both backends (GPU_SCENE_TEST_TIMEOUT)
#   core       the core suite on the device host (CORE_TEST_TIMEOUT)
#   bench      lava_bench with the given arguments (BENCH_TIMEOUT)
#   scene      lava_scene_bench, the default scene on both backends (SCENE_ARGS, SCENE_TIMEOUT)
#   variant    lava_bench at 1e6 rebuilt with VARIANT_FLAGS as extra CUDA flags
#   ncu        one profile of the three neighbour kernels (NCU_TIMEOUT)
#   ensemble   lava_scene_bench --backends cuda --ensemble-only ENSEMBLE_ARGS once per thread count in
#              ENSEMBLE_THREADS (e.g. 1,4,16; default 0, one per core), each under ENSEMBLE_TIMEOUT, to
#              OUTDIR/ensemble.log; once for each ';'-separated set of environment in ENSEMBLE_ENVS (e.g.
#              "default;LAVA_CUDA_SWEEP_LANES=2")
#   multigpu   members per second of the default scene's ensemble (MULTIGPU_MEMBERS, e.g. 100,1000, over
#              MULTIGPU_DURATION s) on 1, 2, 4, ... GPUs up to every GPU of the host, to OUTDIR/multigpu.log
#              (MULTIGPU_TIMEOUT each); then particle-steps per second of one forecast of SPLIT_SIZES particles
#              (default 4e6,16e6) on one GPU and split over 2, 4, ... strips, one per GPU (lava_bench --strips)
#   validate   the CUDA validation sweep, VALIDATE_ARGS, to OUTDIR/validation_cuda.csv (VALIDATE_TIMEOUT)
#   terrain    the real-terrain ladders of docs/benchmarks/terrain_accuracy.md on the GPU: TERRAIN_CASES (flank),
#              TERRAIN_SPACINGS (30,15,7.5,3.75), under TERRAIN_TIMEOUT each, scored against the GPU's finest
#              level into OUTDIR/scores_gpu.csv (docs/benchmarks/terrain_accuracy/ takes it for the report), with
#              its rasters in OUTDIR/terrain_gpu.tgz
#   toggles    solver paths against the defaults, same build, alternated TOGGLE_ROUNDS (2) times: TOGGLES,
#              ';'-separated sets of environment (default: the step loop on one cluster, the Jacobi sweeps alone
#              on one cluster, the persistent loop, the stored couplings off, the one-block sort off), on the
#              default scene's hour (also with
#              --profile, which launches pass by pass), its 6 h and lava_bench at TOGGLE_SIZES
#              (1e2,3e2,1e3,2e3,4e3), to OUTDIR/toggles.log
#   overhead   the isothermal cost against an older tree in BASELINE_SRC (e.g. `git archive` of the commit before
#              a change, carried under build/): lava_bench (GPU at OVERHEAD_SIZES, CPU at 1e5) and the default
#              scene for OVERHEAD_SCENE_S seconds on the GPU, alternated OVERHEAD_ROUNDS times; then lava_bench
#              --thermal once, for what the thermal terms cost
# TARGETS narrows the build to the stages' binaries (default: every one), for a first call that must fit its limit.
# The build lives under the ignored build/device, so a later call on the same warm machine rebuilds only what changed.
set -o pipefail
OUT=${1:-/tmp/lava_out}; shift || true
BENCH_ARGS=("$@")
STAGES=${STAGES:-tests,scenetest,core,bench,scene,variant,ncu,validate}
mkdir -p "$OUT"
B=$PWD/build/device
configure() {  # build dir, extra CUDA flags[, source dir]
  cmake -S "${3:-.}" -B "$1" -DLAVA_WITH_ROS=OFF -DLAVA_WITH_GDAL=OFF -DLAVA_GTEST_SOURCE_DIR=$PWD/.gtest \
        -DCMAKE_CUDA_ARCHITECTURES=90 -DCMAKE_BUILD_TYPE=Release "-DCMAKE_CUDA_FLAGS=$2"
}
{
  date -u; nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.sm,clocks.max.sm --format=csv; nproc
  configure $B "" || exit 1
  cmake --build $B -j16 --target ${TARGETS:-lava_gpu_tests lava_core_tests lava_bench lava_scene_bench lava_validate \
    lava_terrain_accuracy} || exit 1
} > "$OUT/build.log" 2>&1 || { tail -50 "$OUT/build.log"; exit 1; }
tail -2 "$OUT/build.log"
inb() { (cd "$B" && timeout "$@" 2>&1); }
stage_tests() {
  inb ${GPU_TEST_TIMEOUT:-240} ./lava_gpu_tests --gtest_filter="${GPU_TEST_FILTER:--CudaDefaultScene.*}" > "$OUT/gpu_tests.log"
  grep -E "^\[  (PASSED|FAILED) |FAILED" "$OUT/gpu_tests.log" | head -20
}
stage_scenetest() {
  inb ${GPU_SCENE_TEST_TIMEOUT:-300} ./lava_gpu_tests --gtest_filter='CudaDefaultScene.*' > "$OUT/gpu_scene_test.log"
  grep -E "^\[  (PASSED|FAILED) |FAILED|\[ default|^\[       OK \]" "$OUT/gpu_scene_test.log" | head -10
}
stage_core() {
  inb ${CORE_TEST_TIMEOUT:-120} ./lava_core_tests > "$OUT/core_tests.log"; grep -E "^\[  (PASSED|FAILED) " "$OUT/core_tests.log"
}
stage_bench() { inb ${BENCH_TIMEOUT:-200} ./lava_bench "${BENCH_ARGS[@]}" > "$OUT/bench.log"; tail -25 "$OUT/bench.log"; }
stage_scene() { inb ${SCENE_TIMEOUT:-150} ./lava_scene_bench ${SCENE_ARGS:-} > "$OUT/scene.log"; tail -8 "$OUT/scene.log"; }
stage_variant() {
  [ -n "${VARIANT_FLAGS:-}" ] || return 0
  echo "== variant: $VARIANT_FLAGS"
  { configure $B-variant "$VARIANT_FLAGS" && cmake --build $B-variant -j16 --target lava_bench; } > "$OUT/variant_build.log" 2>&1 \
    || { tail -20 "$OUT/variant_build.log"; return 0; }
  (cd $B-variant && timeout ${BENCH_TIMEOUT:-200} ./lava_bench --sizes 1e6 --cpu-max 0 2>&1) > "$OUT/variant_bench.log"
  tail -8 "$OUT/variant_bench.log"
}
stage_ncu() {
  command -v ncu >/dev/null || { echo "no ncu"; return 0; }
  inb ${NCU_TIMEOUT:-120} ncu --clock-control none -k regex:"velocityDevice|gradient(Full)?Device|thickness(Full)?Device" -c 4 \
     --section SpeedOfLight --section Occupancy --section LaunchStats --section MemoryWorkloadAnalysis \
     --section ComputeWorkloadAnalysis --section WarpStateStats \
     ./lava_bench --sizes 1e6 --gpu-steps 2 --cpu-max 0 > "$OUT/ncu.log"
  grep -E "velocityDevice|gradient(Full)?Device|thickness(Full)?Device|Throughput|Duration|Registers|Achieved Occupancy|Theoretical Occupancy|L1/TEX Hit|L2 Hit" "$OUT/ncu.log" | head -60
}
stage_ensemble() {
  local sets=() set envs threads=${ENSEMBLE_THREADS:-0}
  IFS=';' read -ra sets <<< "${ENSEMBLE_ENVS:-default}"
  for set in "${sets[@]}"; do
    envs=(); [ "$set" = default ] || read -ra envs <<< "$set"
    for k in ${threads//,/ }; do
      echo "-- ensemble ${ENSEMBLE_ARGS:-} --ensemble-threads $k, $set" >> "$OUT/ensemble.log"
      inb ${ENSEMBLE_TIMEOUT:-120} env "${envs[@]}" ./lava_scene_bench --backends cuda --ensemble-only \
          ${ENSEMBLE_ARGS:-} --ensemble-threads $k >> "$OUT/ensemble.log"
      echo "$set: $(grep -E "^# cuda ensemble \(" "$OUT/ensemble.log" | tail -1)"
    done
  done
}
stage_multigpu() {
  local all; all=$(nvidia-smi -L | wc -l)
  MULTIGPU_MEMBERS=${MULTIGPU_MEMBERS:-100,1000}
  for m in ${MULTIGPU_MEMBERS//,/ }; do
    for ((g = 1; g <= all; g *= 2)); do
      echo "-- ensemble $m members, ${MULTIGPU_DURATION:-21600} s, --gpus $g of $all" >> "$OUT/multigpu.log"
      inb ${MULTIGPU_TIMEOUT:-300} ./lava_scene_bench --backends cuda --ensemble-only --ensemble "$m" \
          --duration ${MULTIGPU_DURATION:-21600} --gpus $g >> "$OUT/multigpu.log"
      grep -E "^# cuda ensemble" "$OUT/multigpu.log" | tail -1
    done
  done
  local strips=""
  for ((g = 2; g <= all; g *= 2)); do strips="${strips:+$strips,}$g"; done
  [ -n "$strips" ] || strips=2  # one GPU: two strips on it, the split's own cost
  echo "-- split forecasts of ${SPLIT_SIZES:-4e6,16e6} particles, strips $strips of $all GPUs" >> "$OUT/multigpu.log"
  inb ${MULTIGPU_TIMEOUT:-300} ./lava_bench --sizes ${SPLIT_SIZES:-4e6,16e6} --gpu-steps 10 --cpu-max 0 \
      --strips "$strips" >> "$OUT/multigpu.log"
  grep -E "^\| (flat|cone) .*cuda" "$OUT/multigpu.log" | cut -d'|' -f2-7,20
}
stage_validate() {
  [ -n "${VALIDATE_ARGS:-}" ] || return 0
  inb ${VALIDATE_TIMEOUT:-120} ./lava_validate $VALIDATE_ARGS --csv "$OUT/validation_cuda.csv" > "$OUT/validate.log"
  tail -4 "$OUT/validate.log"
}
stage_terrain() {
  local card; card="$(nvidia-smi --query-gpu=name --format=csv,noheader | head -1)"
  for c in ${TERRAIN_CASES:-flank}; do
    LAVA_CARD="$card" inb ${TERRAIN_TIMEOUT:-300} ./lava_terrain_accuracy run --case $c --backend cuda \
      --spacings ${TERRAIN_SPACINGS:-30,15,7.5,3.75} --out "$B/terrain" | tail -6
  done
  inb 120 ./lava_terrain_accuracy score --out "$B/terrain" && cp "$B/terrain/scores.csv" "$OUT/scores_gpu.csv"
  tar -czf "$OUT/terrain_gpu.tgz" -C "$B" terrain  # the rasters, for the report's maps
}
stage_toggles() {
  local sets=() list=${TOGGLES:-LAVA_CUDA_CLUSTER_MAX=1e9;LAVA_CUDA_CLUSTER_SWEEPS_MAX=4096;LAVA_CUDA_PERSISTENT_MAX=1e9;LAVA_CUDA_COUPLING_SLOTS=0;LAVA_CUDA_SMALL_SORT_MAX=0}
  IFS=';' read -ra sets <<< "$list"
  sets=("default" "${sets[@]}")
  for r in $(seq ${TOGGLE_ROUNDS:-2}); do
    for set in "${sets[@]}"; do
      local envs=(); [ "$set" = default ] || read -ra envs <<< "$set"
      run() { (cd "$B" && env "${envs[@]}" timeout 120 "$@" 2>&1); }
      {
        echo "-- $set, round $r"
        run ./lava_scene_bench --backends cuda --duration 3600 | grep -E "^\| cuda" | sed 's/^/1 h /'
        run ./lava_scene_bench --backends cuda --duration 3600 --profile | grep -E "profile"
        run ./lava_scene_bench --backends cuda | grep -E "^\| cuda" | sed 's/^/6 h /'
        run ./lava_bench --sizes ${TOGGLE_SIZES:-1e2,3e2,1e3,2e3,4e3} --gpu-steps 50 --cpu-max 0 | grep -E "^\| (flat|cone) .*cuda" | cut -d'|' -f2-6
      } >> "$OUT/toggles.log"
      grep -E "^(--|1 h|6 h)" "$OUT/toggles.log" | tail -3
    done
  done
}
stage_overhead() {
  [ -d "${BASELINE_SRC:-}" ] || { echo "no BASELINE_SRC"; return 0; }
  # A baseline from before the build dropped Eigen still asks for its headers: lend them where they were carried.
  [ -e "$PWD/.eigen" ] && [ ! -e "$BASELINE_SRC/.eigen" ] && ln -s "$PWD/.eigen" "$BASELINE_SRC/.eigen"
  { configure $B-baseline "" "$BASELINE_SRC" && cmake --build $B-baseline -j16 --target lava_bench lava_scene_bench; } \
    > "$OUT/baseline_build.log" 2>&1 || { tail -20 "$OUT/baseline_build.log"; return 0; }
  cmake --build $B -j16 --target lava_bench lava_scene_bench > /dev/null
  for k in $(seq ${OVERHEAD_ROUNDS:-3}); do
    for tree in baseline current; do
      dir=$B; [ $tree = baseline ] && dir=$B-baseline
      (cd $dir && ./lava_bench --sizes ${OVERHEAD_SIZES:-1e5,1e6} --cpu-max 1e5 --cpu-steps 6 2>&1) > "$OUT/overhead_bench_${tree}_$k.log"
      (cd $dir && timeout 120 ./lava_scene_bench --backends cuda --duration ${OVERHEAD_SCENE_S:-3600} 2>&1) \
        > "$OUT/overhead_scene_${tree}_$k.log"
      echo "$tree $k: $(grep -E '^\| (flat|cone) \| 1000000 \| cuda' "$OUT/overhead_bench_${tree}_$k.log" | cut -d'|' -f2,5 | tr '\n' ' ')" \
           "scene: $(grep -E '^\| cuda' "$OUT/overhead_scene_${tree}_$k.log" | cut -d'|' -f4,5)"
    done
  done
  (cd $B && ./lava_bench --sizes ${OVERHEAD_SIZES:-1e5,1e6} --cpu-max 1e5 --cpu-steps 6 --thermal 2>&1) > "$OUT/overhead_bench_thermal.log"
  grep -E '^\| (flat|cone)' "$OUT/overhead_bench_thermal.log" | cut -d'|' -f2-6
}
for s in ${STAGES//,/ }; do
  echo "== $s ($(date -u +%T))"
  "stage_$s"
done
