# proxbase_daemon: the robot daemon (owns the RT thread). Non-RT library; its loop-body parts
# (drive_link, loop_body) follow the RT rules.
add_library(proxbase_daemon STATIC
  src/comms_bridge.cpp src/daemon.cpp src/drive_link.cpp src/loop_body.cpp src/model_gate.cpp)
target_include_directories(proxbase_daemon PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(proxbase_daemon PUBLIC proxbase_control_rt proxbase_firmware_if
  proxbase_comms proxbase_proxemics_rt proxbase_control_config)
target_compile_options(proxbase_daemon PRIVATE -O2)
proxbase_target_warnings(proxbase_daemon)
set_property(GLOBAL APPEND PROPERTY PROXBASE_APP_LIBRARIES proxbase_daemon)
