#!/usr/bin/env bash
# One complete GPU batch for the device machine (issue 4), as a plain CMake build (no catkin, no GDAL there):
# configure, build, GPU tests (GPU_TEST_TIMEOUT, GPU_SCENE_TEST_TIMEOUT), core tests, throughput benchmark, one ncu profile, default-scene benchmark, and the
# validation sweep on the CUDA variants (issue 5; VALIDATE_ARGS, written to OUTDIR/validation_cuda.csv).
# Usage (from the repository root, with .gtest/ and .eigen/ carried): bench/gpu_batch.sh OUTDIR [lava_bench args]
set -o pipefail
OUT=${1:-/tmp/lava_out}; shift || true
mkdir -p "$OUT"
B=/tmp/b
{
  date -u; nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.sm,clocks.max.sm --format=csv; nproc
  cmake -S . -B $B -DLAVA_WITH_ROS=OFF -DLAVA_WITH_GDAL=OFF -DLAVA_GTEST_SOURCE_DIR=$PWD/.gtest \
        -DCMAKE_CUDA_ARCHITECTURES=90 -DCMAKE_BUILD_TYPE=Release || exit 1
  cmake --build $B -j16 --target lava_gpu_tests lava_core_tests lava_bench lava_scene_bench lava_validate || exit 1
} > "$OUT/build.log" 2>&1 || { tail -50 "$OUT/build.log"; exit 1; }
tail -3 "$OUT/build.log"
# The quick GPU suite first; the default-scene comparison (an hour of the St Helens scene on both backends, over
# a minute) after it with its own limit, so that a slow scene cannot hide the other results (it did once).
(cd $B && timeout ${GPU_TEST_TIMEOUT:-240} ./lava_gpu_tests --gtest_filter='-CudaDefaultScene.*' 2>&1) > "$OUT/gpu_tests.log"
(cd $B && timeout ${GPU_SCENE_TEST_TIMEOUT:-300} ./lava_gpu_tests --gtest_filter='CudaDefaultScene.*' 2>&1) >> "$OUT/gpu_tests.log"
grep -E "^\[  (PASSED|FAILED) |FAILED|\[ default" "$OUT/gpu_tests.log" | head -30
if [ "${CORE_TESTS:-1}" = 1 ]; then
  (cd $B && timeout ${CORE_TEST_TIMEOUT:-120} ./lava_core_tests 2>&1) > "$OUT/core_tests.log"; grep -E "^\[  (PASSED|FAILED) " "$OUT/core_tests.log"
fi
(cd $B && timeout ${BENCH_TIMEOUT:-200} ./lava_bench "$@" 2>&1) > "$OUT/bench.log"; tail -25 "$OUT/bench.log"
(cd $B && timeout ${SCENE_TIMEOUT:-150} ./lava_scene_bench ${SCENE_ARGS:-} 2>&1) > "$OUT/scene.log"; tail -8 "$OUT/scene.log"
if [ -n "${NCU:-}" ] && command -v ncu >/dev/null; then
  (cd $B && timeout ${NCU_TIMEOUT:-120} ncu --clock-control none -k regex:"velocityDevice|gradientDevice|thicknessDevice" -c 3 \
     --section SpeedOfLight --section Occupancy --section LaunchStats --section MemoryWorkloadAnalysis \
     ./lava_bench --sizes 1e6 --gpu-steps 2 --cpu-max 0 2>&1) > "$OUT/ncu.log"
  grep -E "velocityDevice|gradientDevice|thicknessDevice|Throughput|Duration|Registers|Achieved Occupancy|Theoretical Occupancy|L1/TEX Hit|L2 Hit" "$OUT/ncu.log" | head -60
fi
if [ -n "${VALIDATE_ARGS:-}" ]; then
  (cd $B && timeout ${VALIDATE_TIMEOUT:-120} ./lava_validate $VALIDATE_ARGS --csv "$OUT/validation_cuda.csv" 2>&1) > "$OUT/validate.log"
  tail -4 "$OUT/validate.log"
fi
