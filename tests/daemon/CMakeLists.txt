# Daemon tests: host unit tests (loop body over InProcessBus + in-process simulated drives,
# config refusals) and HIL tests (proxbase_hil_sim child on vcan0, daemon in-process, real
# Cyclone DDS). stop_latency_bench is a benchmark (built, never run by ctest).
proxbase_add_unit_test(daemon_loop_test SERIAL SOURCES daemon_loop_test.cpp
  LIBS proxbase_daemon proxbase_hil_sim proxbase_limit_malloc)

# A clean shutdown seen on the bus (no EMCY): the real Daemon over InProcessBus + simulated drives.
proxbase_add_unit_test(daemon_shutdown_test SERIAL SOURCES daemon_shutdown_test.cpp
  LIBS proxbase_daemon proxbase_hil_sim)

proxbase_add_unit_test(daemon_config_test SOURCES daemon_config_test.cpp LIBS proxbase_daemon proxbase_test_pki)
proxbase_add_unit_test(model_gate_test SOURCES model_gate_test.cpp LIBS proxbase_daemon)

# DDS Security with the real plugins on the host loopback (other identities: tests/support/dds_peer).
proxbase_add_unit_test(dds_security_test SOURCES dds_security_test.cpp
  LIBS proxbase_daemon proxbase_hil_sim proxbase_sim_scenario proxbase_test_pki)
target_compile_definitions(dds_security_test PRIVATE PROXBASE_APP_EXE="$<TARGET_FILE:proxbase>")
add_dependencies(dds_security_test dds_peer proxbase)

proxbase_add_hil_test(daemon_hil_test SOURCES daemon_hil_test.cpp
  LIBS proxbase_daemon proxbase_sim_scenario proxbase_test_pki nlohmann_json::nlohmann_json
  TIMEOUT 420)
target_compile_definitions(daemon_hil_test PRIVATE
  PROXBASE_HIL_SIM_EXE="$<TARGET_FILE:proxbase_hil_sim_process>")
add_dependencies(daemon_hil_test proxbase_hil_sim_process dds_peer)

add_executable(stop_latency_bench stop_latency_bench.cpp)
target_link_libraries(stop_latency_bench PRIVATE proxbase_daemon proxbase_hil_sim proxbase_test_pki
  CLI11::CLI11)
target_compile_definitions(stop_latency_bench PRIVATE PROXBASE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
proxbase_target_warnings(stop_latency_bench)
