# proxbase_baseline: the social-force baseline the network is compared with (docs/proxemics.md),
# fitted by pagmo2's genetic algorithm. Not RT; only the `proxbase` tools and tests link it.
add_library(proxbase_baseline STATIC social_force.cpp fit.cpp)
target_include_directories(proxbase_baseline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(proxbase_baseline PUBLIC proxbase_learn proxbase_proxemics_rt Eigen3::Eigen
  PRIVATE Pagmo::pagmo nlohmann_json::nlohmann_json)
# The fit evaluates ~1300 items some 20 000 times; unoptimised it would dominate the test time.
target_compile_options(proxbase_baseline PRIVATE -O3)
proxbase_target_warnings(proxbase_baseline)
proxbase_product_target(proxbase_baseline)
