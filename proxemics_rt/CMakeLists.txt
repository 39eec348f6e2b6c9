# proxemics_rt: what runs in the control loop — features, model file, the fixed-memory engine,
# the comfort predictor, the model swap. RT target: links nothing of the project but RT targets.
# Training and personalisation are in learning/ (non-RT).
add_library(proxbase_proxemics_rt STATIC
  src/comfort_predictor.cpp src/engine.cpp src/engine_load.cpp src/features.cpp src/model_file.cpp
  src/ray_features.cpp src/savitzky_golay.cpp src/world_frame.cpp)
target_include_directories(proxbase_proxemics_rt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(proxbase_proxemics_rt PUBLIC proxbase_common Eigen3::Eigen)
target_compile_options(proxbase_proxemics_rt PRIVATE -O3)
proxbase_target_warnings(proxbase_proxemics_rt)
proxbase_rt_target(proxbase_proxemics_rt)
