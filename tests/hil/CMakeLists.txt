# HIL tests of the drives: the proxbase_hil_sim process plays the two CiA 402 drives on vcan0,
# the master side is firmware_if's Cia402Drive + CanopenMaster on a SocketCanBus.
proxbase_add_hil_test(hil_drives_test SOURCES hil_drives_test.cpp
  LIBS proxbase_firmware_if proxbase_hil_sim proxbase_sim_scenario TIMEOUT 300)
target_compile_definitions(hil_drives_test PRIVATE
  PROXBASE_HIL_SIM_EXE="$<TARGET_FILE:proxbase_hil_sim_process>")
add_dependencies(hil_drives_test proxbase_hil_sim_process)

# The fault campaign (`proxbase faults`, hil_sim/scenario/fault_campaign.hpp): ~2 min in UML.
proxbase_add_hil_test(fault_campaign_hil_test SOURCES fault_campaign_hil_test.cpp
  LIBS proxbase_study_hil nlohmann_json::nlohmann_json TIMEOUT 900)
target_compile_definitions(fault_campaign_hil_test PRIVATE PROXBASE_SIM_EXE="$<TARGET_FILE:proxbase-sim>")
add_dependencies(fault_campaign_hil_test proxbase proxbase-sim proxbase_hil_sim_process)

# The demo's comfort halts under a bounded CPU load on every host core (stress-ng beside the
# UML guest): never more than 2 cm closer than predicted.
add_test(NAME loaded_demo_hil_test
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/loaded_demo_hil_test.sh $<TARGET_FILE:proxbase-sim>
          ${PROXBASE_WITH_VCAN} 80)
set_tests_properties(loaded_demo_hil_test PROPERTIES LABELS hil TIMEOUT 900 RUN_SERIAL TRUE)

# The command plane under attack in the rig (DDS Security on, intruders as dds_peer processes).
proxbase_add_hil_test(security_hil_test SOURCES security_hil_test.cpp
  LIBS proxbase_sim_scenario proxbase_test_pki TIMEOUT 600)
add_dependencies(security_hil_test proxbase proxbase_hil_sim_process dds_peer)
