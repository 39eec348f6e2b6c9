# HIL tests of the drives: the proxbase_hil_sim process plays the two CiA 402 drives on vcan0,
# the master side is firmware_if's Cia402Drive + CanopenMaster on a SocketCanBus.
if(TARGET proxbase_hil_sim_process)
  proxbase_add_hil_test(hil_drives_test SOURCES hil_drives_test.cpp
    LIBS proxbase_firmware_if proxbase_hil_sim proxbase_sim_scenario TIMEOUT 300)
  target_compile_definitions(hil_drives_test PRIVATE
    PROXBASE_HIL_SIM_EXE="$<TARGET_FILE:proxbase_hil_sim_process>")
  add_dependencies(hil_drives_test proxbase_hil_sim_process)
endif()
