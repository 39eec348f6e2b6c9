# Tests: unit tests per module (tests/<module>/), HIL tests on real vcan (label `hil`, run through
# scripts/with_vcan.sh), benchmarks (tests/bench/, built but never run by ctest).
include(GoogleTest)

set(PROXBASE_WITH_VCAN ${CMAKE_SOURCE_DIR}/scripts/with_vcan.sh)

# proxbase_add_test_binary(<name> SOURCES ... LIBS ...): a gtest executable with the project's
# warnings and the source/build/data paths tests use; registered with ctest by the two below.
function(proxbase_add_test_binary name)
  cmake_parse_arguments(arg "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${arg_SOURCES})
  proxbase_target_warnings(${name})
  target_link_libraries(${name} PRIVATE ${arg_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    PROXBASE_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    PROXBASE_BINARY_DIR="${CMAKE_BINARY_DIR}"
    PROXBASE_DEFAULT_SOCNAV1_DIR="${PROXBASE_SOCNAV1_DIR}")
endfunction()

# The arm64 cross build (cmake/toolchains/aarch64-linux-gnu.cmake, build-arm64/) builds every
# test binary and registers with ctest (label unit, run under qemu-aarch64-static by the
# toolchain's CMAKE_CROSSCOMPILING_EMULATOR) the unit tests of these; scripts/test_arm64.sh (in
# the README's test command) cross-builds them and the package's programs
# (${CMAKE_BINARY_DIR}/qemu_test_targets.txt). On the host only, for these reasons:
# - training, fine-tuning, evaluation, SocNav1, the study and the mapping experiments (learning/,
#   not on the robot's RT path; proxemics' evaluate/trainer/socnav1_loader, personalize, mapping,
#   baseline): minutes per case under qemu (a fine-tuning case runs > 5 min);
# - child processes (companion_test, companion_attack_test, the HIL rig): qemu-user runs one
#   program, and the host kernel cannot exec another aarch64 one (no binfmt_misc in CI);
# - the daemon's loop body against the in-process rig in real time (daemon_loop_test: 200 Hz with
#   the simulated drives on their own thread; emulated, cycles overrun the feedback watchdog and
#   the halt tolerances, which are the host's);
# - DDS between processes and the security handshakes (comms_dds_test, dds_security_test): their
#   timing bounds are the host's;
# - HIL tests (vcan, User-Mode Linux) and the browser test: the host's kernel and chromium.
set(PROXBASE_QEMU_TESTS
  # the RT path: engine (every kernel set), features, model file, predictor, swap
  engine_test engine_kernels_test engine_trainer_agreement_test comfort_predictor_test
  features_test model_file_test model_swap_test predict_line_test savitzky_golay_test
  # CANopen codec, the drive, control loop and its watchdogs, the daemon's loop and model gate
  firmware_if_codec_test firmware_if_drive_test firmware_if_rt_alloc_test
  control_approach_controller_test control_stop_latch_test control_watchdogs_test
  control_odometry_test control_rt_loop_test control_allocation_test control_config_test
  daemon_config_test model_gate_test
  hil_sim_drive_test hil_sim_base_test hil_sim_bus_test hil_sim_startup_test
  comms_mailbox_test pki_test install_paths_test limit_malloc_test)
if(CMAKE_CROSSCOMPILING)
  # The package's programs too: tests/app runs proxbase and proxbased, tests/package makes the .deb.
  string(JOIN "\n" qemu_targets ${PROXBASE_QEMU_TESTS} proxbased proxbase proxbase-companion
         proxbase_package_docs)
  file(WRITE ${CMAKE_BINARY_DIR}/qemu_test_targets.txt "${qemu_targets}\n")
endif()

# proxbase_add_unit_test(<name> [SERIAL] SOURCES ... LIBS ...): a gtest binary run natively by
# ctest. SERIAL: its cases run alone (the loop's timing tests: another test process on the two
# cores delays the simulated drives' TPDOs past the feedback watchdog they do not test).
function(proxbase_add_unit_test name)
  cmake_parse_arguments(unit "SERIAL" "" "" ${ARGN})
  proxbase_add_test_binary(${name} ${unit_UNPARSED_ARGUMENTS})
  if(CMAKE_CROSSCOMPILING AND NOT name IN_LIST PROXBASE_QEMU_TESTS)
    return()  # built, run on the host (above)
  endif()
  if(unit_SERIAL)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit RUN_SERIAL TRUE)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
  endif()
endfunction()

# proxbase_add_hil_test(<name> SOURCES ... LIBS ... [TIMEOUT s]): a gtest binary that needs real
# vcan0/vcan1; ctest runs the whole binary once through with_vcan.sh (native vcan or UML).
function(proxbase_add_hil_test name)
  cmake_parse_arguments(arg "" "TIMEOUT" "SOURCES;LIBS" ${ARGN})
  if(NOT arg_TIMEOUT)
    set(arg_TIMEOUT 600)
  endif()
  proxbase_add_test_binary(${name} SOURCES ${arg_SOURCES} LIBS ${arg_LIBS})
  if(CMAKE_CROSSCOMPILING)
    return()  # built, not run: vcan and UML are the host's
  endif()
  add_test(NAME ${name}
    COMMAND ${PROXBASE_WITH_VCAN} --timeout ${arg_TIMEOUT} -- $<TARGET_FILE:${name}>)
  math(EXPR ctest_timeout "${arg_TIMEOUT} + 30")
  # RUN_SERIAL: a UML guest has one CPU and its timing is what the HIL tests' physics tolerances
  # assume; a second guest or a compile job beside it can starve it for 100s of ms.
  set_tests_properties(${name} PROPERTIES LABELS hil TIMEOUT ${ctest_timeout} RUN_SERIAL TRUE)
endfunction()

add_subdirectory(support)
foreach(module common firmware_if hil_sim proxemics baseline comms control daemon hil personalize mapping bench study_hil app
       companion package)
  add_subdirectory(${module})
endforeach()
