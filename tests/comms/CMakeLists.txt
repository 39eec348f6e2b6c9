# comms tests: mailboxes (RT hand-off) and real Cyclone DDS on the host loopback.
proxbase_add_unit_test(comms_mailbox_test SOURCES mailbox_test.cpp
  LIBS proxbase_comms proxbase_limit_malloc)

# Child process for the dead-man test: publishes on the stop topic until it is SIGKILLed.
add_executable(comms_stop_publisher_child stop_publisher_child.cpp)
target_link_libraries(comms_stop_publisher_child PRIVATE proxbase_comms)
proxbase_target_warnings(comms_stop_publisher_child)

proxbase_add_unit_test(comms_dds_test SOURCES dds_test.cpp LIBS proxbase_comms)
target_compile_definitions(comms_dds_test PRIVATE
  PROXBASE_STOP_PUBLISHER_CHILD="$<TARGET_FILE:comms_stop_publisher_child>")
add_dependencies(comms_dds_test comms_stop_publisher_child)

# Benchmark (prints figures; not a ctest test).
add_executable(dds_latency_bench dds_latency_bench.cpp)
target_link_libraries(dds_latency_bench PRIVATE proxbase_comms)
proxbase_target_warnings(dds_latency_bench)

# Benchmark: the cost of DDS Security (latency and start-up, off vs on in one run).
add_executable(dds_security_bench dds_security_bench.cpp)
target_link_libraries(dds_security_bench PRIVATE proxbase_comms proxbase_test_pki)
proxbase_target_warnings(dds_security_bench)

proxbase_add_unit_test(pki_test SOURCES pki_test.cpp LIBS proxbase_pki)
