# proxbase_sim_scenario: the HIL scenarios that run whole processes (drive simulator, daemon,
# simulated person on DDS): the demo and its report. Simulation-side code; never linked by RT code.
add_library(proxbase_sim_scenario STATIC
  src/child_process.cpp src/sim_control_client.cpp src/demo_report.cpp src/hil_rig.cpp
  src/hil_demo.cpp)
target_include_directories(proxbase_sim_scenario PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(proxbase_sim_scenario PUBLIC nlohmann_json::nlohmann_json proxbase_comms
  proxbase_sim_person proxbase_control_config proxbase_pki Threads::Threads)
proxbase_target_warnings(proxbase_sim_scenario)
proxbase_sim_target(proxbase_sim_scenario)

# proxbase_study_hil: the personalisation study's trial source on this rig (`proxbase study`'s
# default mode): preference sessions against the daemon over DDS, the simulator on vcan; and
# the rig kept up for outside clients (`proxbase rig`).
# ... and the fault campaign (`proxbase faults`): rig faults and the recorded-data rows.
add_library(proxbase_study_hil STATIC src/hil_study.cpp src/rig_server.cpp src/fault_campaign.cpp)
target_link_libraries(proxbase_study_hil PUBLIC proxbase_sim_scenario proxbase_sim_study
  proxbase_session proxbase_personalize proxbase_firmware_if proxbase_proxemics_rt)
proxbase_target_warnings(proxbase_study_hil)
proxbase_sim_target(proxbase_study_hil)
