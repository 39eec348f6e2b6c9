# firmware_if unit tests (native) and the SocketCAN HIL test (real vcan0 via with_vcan.sh).
proxbase_add_unit_test(firmware_if_codec_test
  SOURCES canopen_codec_test.cpp pdo_layout_test.cpp cia402_test.cpp wheel_units_test.cpp can_log_test.cpp
          socket_can_bus_test.cpp
  LIBS proxbase_firmware_if)
proxbase_add_unit_test(firmware_if_drive_test
  SOURCES cia402_drive_test.cpp
  LIBS proxbase_firmware_if Threads::Threads)
# Links the counting malloc: every allocation in the guarded RT scopes is a failure.
proxbase_add_unit_test(firmware_if_rt_alloc_test
  SOURCES rt_alloc_test.cpp
  LIBS proxbase_firmware_if proxbase_limit_malloc Threads::Threads)
proxbase_add_hil_test(socket_can_bus_hil_test
  SOURCES socket_can_bus_hil_test.cpp
  LIBS proxbase_firmware_if
  TIMEOUT 180)
