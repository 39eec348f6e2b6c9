# Benchmarks (Google Benchmark): built, never registered with ctest. Same -O3 and default arch
# as the proxemics_rt library, so every row of a table is built with the same flags.
add_executable(proxemics_bench proxemics_bench.cpp)
target_include_directories(proxemics_bench PRIVATE ${CMAKE_SOURCE_DIR}/tests/proxemics
  ${CMAKE_SOURCE_DIR}/proxemics_rt/src)
target_link_libraries(proxemics_bench PRIVATE proxbase_proxemics_rt benchmark::benchmark
  Eigen3::Eigen)
target_compile_options(proxemics_bench PRIVATE -O3)
target_compile_definitions(proxemics_bench PRIVATE PROXBASE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
proxbase_target_warnings(proxemics_bench)

# Accuracy cost of the speed choices on SocNav1 (prints figures; needs the data set at run time).
add_executable(proxemics_accuracy proxemics_accuracy.cpp)
target_link_libraries(proxemics_accuracy PRIVATE proxbase_proxemics_rt proxbase_learn
  Eigen3::Eigen)
target_compile_options(proxemics_accuracy PRIVATE -O3)
target_compile_definitions(proxemics_accuracy PRIVATE PROXBASE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
proxbase_target_warnings(proxemics_accuracy)
