# The companion: unit tests of its parts (pairing, TLS certificate, the web server with a real
# WebSocket client), and the browser test (Debian's chromium driven by playwright-core, run by
# node's test runner) against the real daemon over the in-process CAN bus (inproc_daemon), the
# companion and the app — label `browser`, part of the README's test command.
proxbase_add_unit_test(companion_test SOURCES companion_test.cpp
  LIBS proxbase_companion proxbase_hil_sim proxbase_test_pki)
# CompanionReactionTest runs the real companion and daemon (companion_rig.hpp).
target_include_directories(companion_test PRIVATE ${CMAKE_SOURCE_DIR}/tests/daemon)

# The Stop as a safety function under attack (companion_attack_test.cpp): raw clients against
# the real companion and daemon (companion_rig.hpp). SERIAL: its Stop-ack bounds are timing, and
# its connection floods and descriptor limit would starve another test's sockets.
proxbase_add_unit_test(companion_attack_test SERIAL SOURCES companion_attack_test.cpp
  LIBS proxbase_companion proxbase_hil_sim proxbase_test_pki SQLite::SQLite3)
target_include_directories(companion_attack_test PRIVATE ${CMAKE_SOURCE_DIR}/tests/daemon)
target_compile_definitions(companion_attack_test PRIVATE
  PROXBASE_COMPANION_EXE="$<TARGET_FILE:proxbase-companion>")
add_dependencies(companion_attack_test proxbase-companion)

add_executable(inproc_daemon inproc_daemon.cpp)
target_include_directories(inproc_daemon PRIVATE ${CMAKE_SOURCE_DIR}/tests/daemon)
target_link_libraries(inproc_daemon PRIVATE proxbase_daemon proxbase_hil_sim)
target_compile_definitions(inproc_daemon PRIVATE PROXBASE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
proxbase_target_warnings(inproc_daemon)

add_test(NAME companion_browser_test
  COMMAND node --test ${CMAKE_SOURCE_DIR}/companion/web_test/e2e.test.mjs)
set_tests_properties(companion_browser_test PROPERTIES LABELS browser TIMEOUT 600 RUN_SERIAL TRUE
  ENVIRONMENT "PROXBASE_BUILD_DIR=${CMAKE_BINARY_DIR};PROXBASE_SOURCE_DIR=${CMAKE_SOURCE_DIR}")

# Benchmark (not a test): a tap on Stop -> the quick-stop RPDO; built, never run by ctest.
add_executable(stop_tap_bench stop_tap_bench.cpp)
target_include_directories(stop_tap_bench PRIVATE ${CMAKE_SOURCE_DIR}/tests/daemon)
target_link_libraries(stop_tap_bench PRIVATE proxbase_companion proxbase_hil_sim proxbase_test_pki
  CLI11::CLI11)
target_compile_definitions(stop_tap_bench PRIVATE PROXBASE_COMPANION_EXE="$<TARGET_FILE:proxbase-companion>")
target_compile_definitions(stop_tap_bench PRIVATE PROXBASE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
proxbase_target_warnings(stop_tap_bench)
