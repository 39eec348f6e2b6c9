# common: the vocabulary every module shares — the clock and its time type, angles. Header-only,
# RT (no allocation, no I/O but the clock); every module links it.
add_library(proxbase_common INTERFACE)
target_include_directories(proxbase_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
proxbase_rt_target(proxbase_common)
