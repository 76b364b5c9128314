cmake_minimum_required(VERSION 3.16)
project(lava_forecast VERSION 0.1.0 LANGUAGES CXX)

# One package in layers, each library linking only those below it (docs/method.md, "Layers"):
#   lava_core (model, CPU backend) <- lava_cuda (CUDA backend) <- lava_backends (backend choice)
#   <- lava_driver (forecasts, ensembles) <- lava_formats (.asc, summary.json) and lava_validation
#   <- lava_io (GDAL, YAML, maps) <- lava_sim, lava_ros <- forecast_node.
# Without catkin or GDAL (the GPU machine) everything up to lava_formats and lava_validation builds, with the
# tests and benchmarks that use only those.
set(CMAKE_CXX_STANDARD 17)  # C++20 breaks the generated ROS message headers
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(LAVA_WITH_CUDA "build the CUDA backend when nvcc is found" ON)
option(LAVA_WITH_ROS "build the ROS node when catkin is found" ON)
option(LAVA_WITH_GDAL "build GDAL/YAML I/O and the CLI when found" ON)
option(LAVA_BUILD_TESTS "build the gtest suites" ON)
set(LAVA_GTEST_SOURCE_DIR "" CACHE PATH "GoogleTest sources to build when no installed GTest is found")
option(LAVA_SANITIZE "AddressSanitizer + UndefinedBehaviorSanitizer on every host target (scripts/test-sanitizers)" OFF)
option(LAVA_FUZZ "clang only: libFuzzer binaries fuzz_<target> (scripts/fuzz); implies LAVA_SANITIZE" OFF)
if(LAVA_FUZZ)
  set(LAVA_SANITIZE ON)
  add_compile_options(-fsanitize=fuzzer-no-link)  # coverage for every library the targets call
endif()
if(LAVA_SANITIZE)
  # Any abort is a failure: UBSan reports become errors instead of warnings.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(OpenMP)
find_package(Threads REQUIRED)

set(LAVA_HAVE_CUDA OFF)
if(LAVA_WITH_CUDA)
  include(CheckLanguage)
  if(NOT CMAKE_CUDA_COMPILER AND EXISTS /usr/local/cuda/bin/nvcc)
    set(CMAKE_CUDA_COMPILER /usr/local/cuda/bin/nvcc)
  endif()
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      set(CMAKE_CUDA_ARCHITECTURES "80;86;90")  # explicit: `native` fails on machines without a GPU
    endif()
    enable_language(CUDA)
    set(CMAKE_CUDA_STANDARD 17)
    set(LAVA_HAVE_CUDA ON)
  endif()
endif()
message(STATUS "lava_forecast: CUDA backend ${LAVA_HAVE_CUDA}")

# ---------------------------------------------------------------- ROS (catkin) -------------------------------
set(LAVA_HAVE_ROS OFF)
if(LAVA_WITH_ROS)
  find_package(catkin QUIET)
  if(catkin_FOUND)
    set(LAVA_HAVE_ROS ON)
  endif()
endif()
if(LAVA_HAVE_ROS)
  include(cmake/ros.cmake)
endif()

# A library of the sources in src/<dir>, linking `deps` publicly.
function(lava_add_library name dir)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${dir}/*.cpp)
  add_library(${name} STATIC ${sources})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(${name} PUBLIC ${ARGN})
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# ---------------------------------------------------------------- core and backends --------------------------
# The model and its CPU backend: no CUDA, no files, no ROS.
lava_add_library(lava_core core Threads::Threads)
if(OpenMP_CXX_FOUND)
  target_link_libraries(lava_core PUBLIC OpenMP::OpenMP_CXX)
endif()

set(LAVA_BACKEND_LIBS lava_core)
if(LAVA_HAVE_CUDA)
  file(GLOB LAVA_CUDA_SOURCES CONFIGURE_DEPENDS src/cuda/*.cu)
  if(LAVA_CUDA_SOURCES)
    add_library(lava_cuda STATIC ${LAVA_CUDA_SOURCES})
    target_link_libraries(lava_cuda PUBLIC lava_core)
    target_compile_options(lava_cuda PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--expt-relaxed-constexpr -diag-suppress 20012 -lineinfo>)
    set_target_properties(lava_cuda PROPERTIES POSITION_INDEPENDENT_CODE ON CUDA_SEPARABLE_COMPILATION OFF)
    list(APPEND LAVA_BACKEND_LIBS lava_cuda)
  endif()
endif()

# The choice of backend (makeSolver, cudaAvailable, makeSolverBatch): the one library that knows every backend.
lava_add_library(lava_backends backends ${LAVA_BACKEND_LIBS})
if(TARGET lava_cuda)
  target_compile_definitions(lava_backends PUBLIC LAVA_HAVE_CUDA=1)
endif()

# Forecasts over a chosen backend: the driver, ensembles, resolution by deadline.
lava_add_library(lava_driver driver lava_backends)
# File formats without GDAL: ESRI ASCII grids and summary.json (the GPU machine reads .asc through it).
lava_add_library(lava_formats formats lava_driver)
# The validation suite: analytic and real-terrain cases run through the driver.
lava_add_library(lava_validation validation lava_driver)

# ---------------------------------------------------------------- I/O and CLI --------------------------------
# A fuzz target of a decoder of outside data (test/fuzz/fuzz_NAME.cpp), linked to the given libraries.
# The ordinary build replays its seed corpus through the same entry point (ctest label "fuzz"); LAVA_FUZZ also
# builds the libFuzzer binary fuzz_NAME.
function(lava_add_fuzz_target name)
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/test/fuzz/fuzz_${name}.cpp)
  add_executable(fuzz_${name}_replay ${src} ${CMAKE_CURRENT_SOURCE_DIR}/test/fuzz/replay_main.cpp)
  target_link_libraries(fuzz_${name}_replay PRIVATE ${ARGN})
  if(LAVA_BUILD_TESTS)
    enable_testing()
    add_test(NAME fuzz_corpus_${name} COMMAND fuzz_${name}_replay ${CMAKE_CURRENT_SOURCE_DIR}/test/fuzz/corpus/${name})
    set_tests_properties(fuzz_corpus_${name} PROPERTIES LABELS fuzz TIMEOUT 300)
  endif()
  if(LAVA_FUZZ)
    add_executable(fuzz_${name} ${src})
    target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  endif()
endfunction()
# The nowcast's checkpoints: ~load_state reads any file a user names.
lava_add_fuzz_target(checkpoint lava_driver)

set(LAVA_HAVE_IO OFF)
if(LAVA_WITH_GDAL)
  find_package(GDAL QUIET)
  find_package(yaml-cpp QUIET)
  find_package(PkgConfig QUIET)
  if(PkgConfig_FOUND)
    pkg_check_modules(CAIRO QUIET IMPORTED_TARGET cairo)  # the PNG maps
  endif()
  if(GDAL_FOUND AND yaml-cpp_FOUND AND CAIRO_FOUND)
    set(LAVA_HAVE_IO ON)
  endif()
endif()
message(STATUS "lava_forecast: GDAL/YAML/cairo I/O and CLI ${LAVA_HAVE_IO}, ROS node ${LAVA_HAVE_ROS}")
if(LAVA_HAVE_IO)
  if(TARGET GDAL::GDAL)
    lava_add_library(lava_io io lava_formats GDAL::GDAL yaml-cpp)
  else()
    lava_add_library(lava_io io lava_formats ${GDAL_LIBRARIES} yaml-cpp)
    target_include_directories(lava_io PUBLIC ${GDAL_INCLUDE_DIRS})
  endif()
  target_link_libraries(lava_io PRIVATE PkgConfig::CAIRO)
  target_compile_definitions(lava_io PRIVATE LAVA_VERSION="${PROJECT_VERSION}")  # named by the products

  add_executable(lava_sim src/cli/lava_sim.cpp)
  target_link_libraries(lava_sim PRIVATE lava_io lava_formats)

  foreach(t scene_yaml raster)
    lava_add_fuzz_target(${t} lava_io)
  endforeach()
  lava_add_fuzz_target(ascii_grid lava_formats)
endif()

# ---------------------------------------------------------------- benchmark ----------------------------------
file(GLOB LAVA_BENCH_SOURCES CONFIGURE_DEPENDS bench/*.cpp)
foreach(src ${LAVA_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE lava_validation lava_formats)
  target_compile_definitions(${name} PRIVATE LAVA_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
endforeach()

# ---------------------------------------------------------------- tests --------------------------------------
if(LAVA_BUILD_TESTS)
  find_package(GTest QUIET)
  if(NOT GTest_FOUND AND LAVA_GTEST_SOURCE_DIR)
    add_subdirectory(${LAVA_GTEST_SOURCE_DIR} ${CMAKE_BINARY_DIR}/googletest EXCLUDE_FROM_ALL)
    add_library(GTest::gtest_main ALIAS gtest_main)
    set(GTest_FOUND ON)
  endif()
  if(GTest_FOUND)
    enable_testing()
    include(GoogleTest)
    set(LAVA_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/test/data)
    file(GLOB LAVA_CORE_TESTS CONFIGURE_DEPENDS test/core/*.cpp)
    add_executable(lava_core_tests ${LAVA_CORE_TESTS})
    target_link_libraries(lava_core_tests PRIVATE lava_validation lava_formats GTest::gtest_main)
    target_compile_definitions(lava_core_tests PRIVATE LAVA_TEST_DATA_DIR="${LAVA_TEST_DATA_DIR}"
                               LAVA_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
    gtest_discover_tests(lava_core_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS core)
    if(LAVA_HAVE_CUDA AND TARGET lava_cuda)
      file(GLOB LAVA_GPU_TESTS CONFIGURE_DEPENDS test/gpu/*.cpp)
      if(LAVA_GPU_TESTS)
        add_executable(lava_gpu_tests ${LAVA_GPU_TESTS})
        target_link_libraries(lava_gpu_tests PRIVATE lava_validation lava_formats GTest::gtest_main)
        target_compile_definitions(lava_gpu_tests PRIVATE LAVA_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
        gtest_discover_tests(lava_gpu_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS gpu)
      endif()
    endif()
    if(LAVA_HAVE_IO)
      file(GLOB LAVA_IO_TESTS CONFIGURE_DEPENDS test/io/*.cpp)
      add_executable(lava_io_tests ${LAVA_IO_TESTS})
      target_link_libraries(lava_io_tests PRIVATE lava_io lava_formats PkgConfig::CAIRO GTest::gtest_main)
      target_compile_definitions(lava_io_tests PRIVATE LAVA_TEST_DATA_DIR="${LAVA_TEST_DATA_DIR}"
                                 LAVA_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                                 LAVA_SIM_EXE="$<TARGET_FILE:lava_sim>")
      add_dependencies(lava_io_tests lava_sim)
      gtest_discover_tests(lava_io_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS io)
    endif()
  else()
    message(WARNING "lava_forecast: GTest not found, tests are not built")
  endif()
endif()
