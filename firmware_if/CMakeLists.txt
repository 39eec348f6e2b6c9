# firmware_if: CANopen / CiA 402 wire protocol to the motor drives and the SocketCAN transport.
# RT library: no DDS, no proxemics, no heap in RT functions (see README.md).
set(firmware_if_sources
  src/cia402.cpp
  src/canopen_codec.cpp
  src/pdo_layout.cpp
  src/in_process_bus.cpp
  src/socket_can_bus.cpp
  src/cia402_drive.cpp
  src/canopen_master.cpp
  src/can_log.cpp
)
add_library(proxbase_firmware_if STATIC ${firmware_if_sources})
target_include_directories(proxbase_firmware_if PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(proxbase_firmware_if PUBLIC proxbase_common)
proxbase_target_warnings(proxbase_firmware_if)
proxbase_rt_target(proxbase_firmware_if)
