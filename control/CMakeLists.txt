# control: the real-time loop, approach controller, odometry, watchdogs, stop latch (RT library),
# the YAML configuration (non-RT library) and the daemon that wires them to the drives and DDS.
#   proxbase_control_rt     (src/)     RT path: no allocation, no exceptions, no blocking.
#   proxbase_control_config (config/)  robot.yaml loading and validation (yaml-cpp, non-RT).
#   proxbase_daemon         (daemon/)  owns the RT thread.
add_library(proxbase_control_rt STATIC
  src/approach_controller.cpp src/odometry.cpp src/perf_counter.cpp src/rt_loop.cpp
  src/stop_latch.cpp src/types.cpp src/watchdogs.cpp)
target_include_directories(proxbase_control_rt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(proxbase_control_rt PUBLIC proxbase_common Threads::Threads)
target_compile_options(proxbase_control_rt PRIVATE -O2)
proxbase_target_warnings(proxbase_control_rt)
proxbase_rt_target(proxbase_control_rt)

add_library(proxbase_control_config STATIC config/robot_config.cpp config/drive_eds.cpp)
target_include_directories(proxbase_control_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(proxbase_control_config PUBLIC proxbase_control_rt proxbase_install_paths
  proxbase_firmware_if PRIVATE yaml-cpp Boost::boost)
proxbase_target_warnings(proxbase_control_config)
proxbase_product_target(proxbase_control_config)

add_subdirectory(daemon)
