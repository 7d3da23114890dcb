cmake_minimum_required(VERSION 3.20)
project(pupiltrack VERSION 0.1 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Warnings on for our code; third-party headers come in as SYSTEM includes.
add_compile_options(-Wall -Wextra)

# libFuzzer harnesses of the shot readers (fuzz/, scripts/fuzz.sh). Off by
# default; clang only. ON instruments every library of this build for
# coverage and with AddressSanitizer + UndefinedBehaviorSanitizer, so use a
# separate build folder (scripts/fuzz.sh uses build-fuzz/).
option(PUPILTRACK_FUZZ "Build the libFuzzer harnesses in fuzz/ (clang only)" OFF)
# The same harnesses without libFuzzer, replaying fuzz/corpus/ once as ctest
# tests "fuzz/<reader>_replay" (any compiler; scripts/sanitize.sh sets it).
option(PUPILTRACK_FUZZ_REPLAY "Build the fuzz harnesses as corpus replay tests" OFF)
if(PUPILTRACK_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PUPILTRACK_FUZZ needs clang (e.g. -DCMAKE_CXX_COMPILER=clang++), "
                        "this is ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
# OpenCV: Debian's per-module -dev packages ship no CMake config (only the
# libopencv-dev metapackage does, with every module), so the modules used are
# found one by one (cmake/pupiltrack.cmake defines OpenCV::<module> targets).
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
# OpenEXR brings Imath. Debian 12's libimath-dev lists the Python bindings of
# python3-imath among its targets and, without that package, prints a block
# about the missing file at every configure: harmless (nothing here uses the
# bindings), so the status lines of this one find_package are not shown unless
# the user asks for them (`cmake --log-level=STATUS` or a CMAKE_MESSAGE_LOG_LEVEL
# of their own). Warnings and errors still show.
if(NOT DEFINED CMAKE_MESSAGE_LOG_LEVEL)
  set(CMAKE_MESSAGE_LOG_LEVEL NOTICE)
  find_package(OpenEXR REQUIRED)
  unset(CMAKE_MESSAGE_LOG_LEVEL)
else()
  find_package(OpenEXR REQUIRED)
endif()
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)
include(cmake/pupiltrack.cmake)
pt_find_opencv(core imgproc video features2d calib3d imgcodecs)

# Where the shared specification and reference data live (beside the clone).
set(PT_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "The shared/ folder")

enable_testing()

# Libraries, in layering order (see ../shared/DESIGN.md).
foreach(module core lie imu lensmodel imageio datasets_synth tracker solver eval exports pipeline)
  if(EXISTS "${CMAKE_SOURCE_DIR}/${module}/CMakeLists.txt")
    add_subdirectory(${module})
  endif()
endforeach()

add_subdirectory(cli)

foreach(module core lie imu lensmodel imageio datasets_synth tracker solver eval exports pipeline cli)
  if(EXISTS "${CMAKE_SOURCE_DIR}/tests/${module}/CMakeLists.txt")
    add_subdirectory(tests/${module})
  endif()
endforeach()

option(PUPILTRACK_SLOW_TESTS "Register the slow statistical checks of tests/slow/" OFF)
if(PUPILTRACK_SLOW_TESTS)
  add_subdirectory(tests/slow)
endif()

if(PUPILTRACK_FUZZ OR PUPILTRACK_FUZZ_REPLAY)
  add_subdirectory(fuzz)
endif()

if(EXISTS "${CMAKE_SOURCE_DIR}/bench/CMakeLists.txt")
  add_subdirectory(bench)
endif()
