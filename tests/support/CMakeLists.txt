# Test-only support: the allocation/page-fault counting guard (LimitMalloc).
add_library(proxbase_limit_malloc STATIC limit_malloc.cpp)
target_include_directories(proxbase_limit_malloc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
proxbase_target_warnings(proxbase_limit_malloc)
proxbase_add_unit_test(limit_malloc_test SOURCES limit_malloc_test.cpp LIBS proxbase_limit_malloc)
