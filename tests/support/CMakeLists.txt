# Test-only support: the allocation/page-fault counting guard (LimitMalloc).
add_library(proxbase_limit_malloc STATIC limit_malloc.cpp)
target_include_directories(proxbase_limit_malloc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
proxbase_target_warnings(proxbase_limit_malloc)
proxbase_add_unit_test(limit_malloc_test SOURCES limit_malloc_test.cpp LIBS proxbase_limit_malloc)

# A second DDS identity for tests (one identity per process in Cyclone): dds_peer.cpp says how.
add_executable(dds_peer dds_peer.cpp)
target_link_libraries(dds_peer PRIVATE proxbase_comms)
proxbase_target_warnings(dds_peer)

# A throw-away PKI per test process (test_pki.hpp).
add_library(proxbase_test_pki INTERFACE)
target_include_directories(proxbase_test_pki INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(proxbase_test_pki INTERFACE proxbase_pki)
target_compile_definitions(proxbase_test_pki INTERFACE PROXBASE_DDS_PEER_EXE="$<TARGET_FILE:dds_peer>")
