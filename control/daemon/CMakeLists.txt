# control/daemon: the robot daemon.
#   proxbase_rt_core  the RT core: one loop cycle (loop_body), the safety stage and the cyclic half of the drive
#                     link, on top of the RT libraries (codec and drive driver, controller, latch,
#                     watchdogs, engine, mailboxes). RT target: links only RT targets.
#   proxbase_daemon   owns the RT thread; wires the core to SocketCAN, DDS and the model files
#                     (non-RT: configure allocates, activate enables, the loop only runs).
add_library(proxbase_rt_core STATIC src/drive_link.cpp src/loop_body.cpp src/safety_stage.cpp)
target_include_directories(proxbase_rt_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(proxbase_rt_core PUBLIC proxbase_control_rt proxbase_firmware_if
  proxbase_proxemics_rt proxbase_comms_mailbox)
target_compile_options(proxbase_rt_core PRIVATE -O2)
proxbase_target_warnings(proxbase_rt_core)
proxbase_rt_target(proxbase_rt_core)

add_library(proxbase_daemon STATIC src/comms_bridge.cpp src/daemon.cpp src/message_adapters.cpp
  src/model_gate.cpp)
target_include_directories(proxbase_daemon PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(proxbase_daemon PUBLIC proxbase_rt_core proxbase_comms
  proxbase_control_config)
target_compile_options(proxbase_daemon PRIVATE -O2)
proxbase_target_warnings(proxbase_daemon)
proxbase_product_target(proxbase_daemon)
