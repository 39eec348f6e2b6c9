# The robot's Debian package (packaging/): built by cpack from this build, checked (its files,
# control data, lintian, systemd-analyze verify on its units), and run: the extracted proxbased
# and tools against the HIL rig on vcan (package_hil_test).
set(PROXBASE_PACKAGE_DIR ${CMAKE_BINARY_DIR}/packages)
add_test(NAME package_builds_with_cpack
  COMMAND ${CMAKE_COMMAND} -E env --unset=DESTDIR
          ${CMAKE_CPACK_COMMAND} --config ${CMAKE_BINARY_DIR}/CPackConfig.cmake -B ${PROXBASE_PACKAGE_DIR}
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(package_builds_with_cpack PROPERTIES LABELS unit FIXTURES_SETUP proxbase_deb
  TIMEOUT 300)

add_test(NAME package_has_the_robot_files_passes_lintian_and_systemd_verify
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package_checks.sh ${PROXBASE_PACKAGE_DIR})
set_tests_properties(package_has_the_robot_files_passes_lintian_and_systemd_verify PROPERTIES
  LABELS unit FIXTURES_REQUIRED proxbase_deb TIMEOUT 300)
# The arm64 cross build: the same checks on proxbase_*_arm64.deb, and its architecture (control
# field, aarch64 ELF executables); the packaged `proxbase config check` runs under qemu.
if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
  list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " emulator)
  set_tests_properties(package_has_the_robot_files_passes_lintian_and_systemd_verify PROPERTIES
    ENVIRONMENT "PROXBASE_DEB_ARCH=arm64;PROXBASE_RUN_TARGET=${emulator}")
  return()  # package_hil_test runs the package's programs on vcan: the host's
endif()

proxbase_add_hil_test(package_hil_test SOURCES package_hil_test.cpp
  LIBS proxbase_sim_scenario proxbase_personalize TIMEOUT 600)
target_include_directories(package_hil_test PRIVATE ${CMAKE_SOURCE_DIR}/tests/daemon)
target_compile_definitions(package_hil_test PRIVATE PROXBASE_PACKAGE_DIR="${PROXBASE_PACKAGE_DIR}")
set_tests_properties(package_hil_test PROPERTIES FIXTURES_REQUIRED proxbase_deb)
add_dependencies(package_hil_test proxbase_hil_sim_process)
