# The HIL study (`proxbase-sim study`'s default mode) end to end: proxbase-sim starts the
# drive simulator on vcan and the daemon, runs preference sessions over DDS into the SQLite
# store, personalizes and hot-swaps the daemon's model; one person, few trials.
proxbase_add_hil_test(study_hil_test SOURCES study_hil_test.cpp
  LIBS proxbase_personalize nlohmann_json::nlohmann_json TIMEOUT 420)
target_compile_definitions(study_hil_test PRIVATE PROXBASE_SIM_EXE="$<TARGET_FILE:proxbase-sim>")
add_dependencies(study_hil_test proxbase-sim proxbase_hil_sim_process)

# `proxbase-sim rig` kept up in the background, `proxbase session` / `personalize` / `radius` run
# against it as separate commands, as on the robot.
proxbase_add_hil_test(rig_cli_hil_test SOURCES rig_cli_hil_test.cpp
  LIBS proxbase_personalize proxbase_sim_scenario TIMEOUT 480)
target_compile_definitions(rig_cli_hil_test PRIVATE PROXBASE_APP_EXE="$<TARGET_FILE:proxbase>"
  PROXBASE_SIM_EXE="$<TARGET_FILE:proxbase-sim>")
add_dependencies(rig_cli_hil_test proxbase proxbase-sim proxbase_hil_sim_process)
