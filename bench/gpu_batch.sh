#!/usr/bin/env bash
# One complete GPU batch for the device machine (issues 4 and 5), as a plain CMake build (no catkin, no GDAL there).
# Usage (from the repository root, with .gtest/ and .eigen/ carried): bench/gpu_batch.sh OUTDIR [lava_bench args]
# STAGES picks what runs, in this order (default all): tests (GPU suite, then the default-scene comparison with its
# own limit, then the core suite), bench (lava_bench), variant (lava_bench at 1e6 rebuilt with VARIANT_FLAGS as
# extra CUDA flags), ncu (one profile of the neighbour kernels), scene (the default scene on both backends),
# validate (the CUDA validation sweep, VALIDATE_ARGS, to OUTDIR/validation_cuda.csv). The build lives under the
# ignored build/device, so a later call on the same warm machine rebuilds only what changed.
set -o pipefail
OUT=${1:-/tmp/lava_out}; shift || true
STAGES=",${STAGES:-tests,bench,variant,ncu,scene,validate},"
has() { [[ "$STAGES" == *",$1,"* ]]; }
mkdir -p "$OUT"
B=$PWD/build/device
configure() {  # build dir, extra CUDA flags
  cmake -S . -B "$1" -DLAVA_WITH_ROS=OFF -DLAVA_WITH_GDAL=OFF -DLAVA_GTEST_SOURCE_DIR=$PWD/.gtest \
        -DCMAKE_CUDA_ARCHITECTURES=90 -DCMAKE_BUILD_TYPE=Release "-DCMAKE_CUDA_FLAGS=$2"
}
{
  date -u; nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.sm,clocks.max.sm --format=csv; nproc
  configure $B "" || exit 1
  cmake --build $B -j16 --target lava_gpu_tests lava_core_tests lava_bench lava_scene_bench lava_validate || exit 1
} > "$OUT/build.log" 2>&1 || { tail -50 "$OUT/build.log"; exit 1; }
tail -2 "$OUT/build.log"
if has tests; then
  # The quick GPU suite first; the default-scene comparison after it with its own limit, so that a slow scene
  # cannot hide the other results (it did once).
  (cd $B && timeout ${GPU_TEST_TIMEOUT:-240} ./lava_gpu_tests --gtest_filter='-CudaDefaultScene.*' 2>&1) > "$OUT/gpu_tests.log"
  (cd $B && timeout ${GPU_SCENE_TEST_TIMEOUT:-300} ./lava_gpu_tests --gtest_filter='CudaDefaultScene.*' 2>&1) >> "$OUT/gpu_tests.log"
  grep -E "^\[  (PASSED|FAILED) |FAILED|\[ default|^\[       OK \] CudaDefault" "$OUT/gpu_tests.log" | head -30
  (cd $B && timeout ${CORE_TEST_TIMEOUT:-120} ./lava_core_tests 2>&1) > "$OUT/core_tests.log"
  grep -E "^\[  (PASSED|FAILED) " "$OUT/core_tests.log"
fi
if has bench; then
  (cd $B && timeout ${BENCH_TIMEOUT:-200} ./lava_bench "$@" 2>&1) > "$OUT/bench.log"; tail -25 "$OUT/bench.log"
fi
if has variant && [ -n "${VARIANT_FLAGS:-}" ]; then
  echo "== variant: $VARIANT_FLAGS"
  { configure $B-variant "$VARIANT_FLAGS" && cmake --build $B-variant -j16 --target lava_bench; } > "$OUT/variant_build.log" 2>&1 \
    || tail -20 "$OUT/variant_build.log"
  (cd $B-variant && timeout ${BENCH_TIMEOUT:-200} ./lava_bench --sizes 1e6 --cpu-max 0 2>&1) > "$OUT/variant_bench.log"
  tail -8 "$OUT/variant_bench.log"
fi
if has ncu && command -v ncu >/dev/null; then
  (cd $B && timeout ${NCU_TIMEOUT:-120} ncu --clock-control none -k regex:"velocityDevice|gradientDevice|thicknessDevice" -c 3 \
     --section SpeedOfLight --section Occupancy --section LaunchStats --section MemoryWorkloadAnalysis \
     ./lava_bench --sizes 1e6 --gpu-steps 2 --cpu-max 0 2>&1) > "$OUT/ncu.log"
  grep -E "velocityDevice|gradientDevice|thicknessDevice|Throughput|Duration|Registers|Achieved Occupancy|Theoretical Occupancy|L1/TEX Hit|L2 Hit" "$OUT/ncu.log" | head -60
fi
if has scene; then
  (cd $B && timeout ${SCENE_TIMEOUT:-150} ./lava_scene_bench ${SCENE_ARGS:-} 2>&1) > "$OUT/scene.log"; tail -8 "$OUT/scene.log"
fi
if has validate && [ -n "${VALIDATE_ARGS:-}" ]; then
  (cd $B && timeout ${VALIDATE_TIMEOUT:-120} ./lava_validate $VALIDATE_ARGS --csv "$OUT/validation_cuda.csv" 2>&1) > "$OUT/validate.log"
  tail -4 "$OUT/validate.log"
fi
