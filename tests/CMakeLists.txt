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

# proxbase_add_unit_test(<name> [SERIAL] SOURCES ... LIBS ...): a gtest binary run natively by
# ctest. SERIAL: its cases run alone (the loop's timing tests: another test process on the two
# cores delays the simulated drives' TPDOs past the feedback watchdog they do not test).
function(proxbase_add_unit_test name)
  cmake_parse_arguments(unit "SERIAL" "" "" ${ARGN})
  proxbase_add_test_binary(${name} ${unit_UNPARSED_ARGUMENTS})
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
