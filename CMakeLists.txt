cmake_minimum_required(VERSION 3.25)
project(proxbase VERSION 0.1.0 LANGUAGES C CXX)

# C is needed: Cyclone DDS's idlc emits C (compound literals), compiled as C in comms/.
set(CMAKE_C_STANDARD 11)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(PROXBASE_WERROR "Treat warnings as errors (on in CI)" OFF)
option(PROXBASE_FUZZ "Build only the libFuzzer harnesses (fuzz/) and the libraries they need, \
instrumented (clang; scripts/fuzz.sh configures build-fuzz/ with it)" OFF)
set(PROXBASE_SOCNAV1_DIR "${CMAKE_SOURCE_DIR}/../shared/datasets/socnav1"
    CACHE PATH "SocNav1 data set (read-only; never copied into the tree)")

include(cmake/proxbase_warnings.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CycloneDDS REQUIRED)
# Tests and benchmarks only with BUILD_TESTING (CTest's switch, on by default): a robot's build
# (the Debian package) configures with -DBUILD_TESTING=OFF and needs neither GoogleTest nor
# Google Benchmark.
include(CTest)
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
endif()
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(OpenSSL 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(Pagmo 2.18 REQUIRED)  # the social-force baseline's genetic algorithm (learning/baseline/)


if(PROXBASE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PROXBASE_FUZZ needs clang (libFuzzer): configure with CC=clang CXX=clang++")
  endif()
  # Everything in this configuration is instrumented, the libraries too: libFuzzer's coverage
  # feedback and the ASan/UBSan checks must reach the code under test, not only the harness.
  # Any UBSan finding aborts (a crash the run reports), instead of a message it would go past.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  # Only the modules the harnesses link (no tests, benchmarks, DDS or app), and of those only the
  # targets a harness needs: EXCLUDE_FROM_ALL leaves the rest (the daemon, which needs DDS, the
  # trainer) out of `cmake --build build-fuzz`.
  add_subdirectory(common)
  add_subdirectory(firmware_if EXCLUDE_FROM_ALL)
  add_subdirectory(proxemics_rt EXCLUDE_FROM_ALL)
  add_subdirectory(control EXCLUDE_FROM_ALL)
  add_subdirectory(fuzz)
else()
  # Module order follows the dependency order; the RT targets never link the non-RT ones and
  # the product never links the simulator (checked below).
  add_subdirectory(common)
  add_subdirectory(firmware_if)
  add_subdirectory(proxemics_rt)
  add_subdirectory(comms)
  add_subdirectory(control)
  add_subdirectory(learning)
  add_subdirectory(companion)
  add_subdirectory(hil_sim)
  add_subdirectory(app)
  if(BUILD_TESTING)
    add_subdirectory(tests)
  endif()
  add_subdirectory(packaging)
  proxbase_check_architecture()
endif()
