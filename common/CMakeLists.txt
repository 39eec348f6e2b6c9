# common: the vocabulary every module shares — the clock and its time type, angles. Header-only,
# RT (no allocation, no I/O but the clock); every module links it.
add_library(proxbase_common INTERFACE)
target_include_directories(proxbase_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
proxbase_rt_target(proxbase_common)

# Where the installed or the build tree's files are (install/): non-RT, reads /proc/self/exe;
# the default of every executable's path option comes from it.
add_library(proxbase_install_paths STATIC install/install_paths.cpp)
target_include_directories(proxbase_install_paths PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/install/include)
target_compile_definitions(proxbase_install_paths PRIVATE PROXBASE_SOURCE_TREE="${CMAKE_SOURCE_DIR}")
proxbase_target_warnings(proxbase_install_paths)
proxbase_product_target(proxbase_install_paths)
