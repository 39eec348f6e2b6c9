# Tests naming an executable target as their command run under CMAKE_CROSSCOMPILING_EMULATOR in
# the arm64 cross build (qemu-aarch64-static).
# The executables' shape: proxbased (the robot daemon) links the daemon's product code only (no
# simulator, training, personalisation, session client or SQLite); the proxbase tools link no
# simulator; proxbased refuses to start without DDS Security credentials, naming what to do.
add_test(NAME proxbased_links_only_the_product
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/links_only_the_product.sh $<TARGET_FILE:proxbased>
          "proxbase::daemon::Daemon::configure"
          "proxbase::hil_sim|proxbase::learn|proxbase::personalize|proxbase::session|sqlite3_"
          "the simulator, training, personalisation or the preference store")
add_test(NAME proxbase_tools_link_no_simulator
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/links_only_the_product.sh $<TARGET_FILE:proxbase>
          "proxbase::session::run_session"
          "proxbase::hil_sim|proxbase::learn::random_search|proxbase::learn::cross_validate|proxbase::learn::train_model"
          "the simulator or the training tools")
add_test(NAME proxbased_refuses_to_start_without_a_pki
  COMMAND proxbased --config ${CMAKE_SOURCE_DIR}/config/robot.yaml
          --set dds.security.pki=/nonexistent/pki)
set_tests_properties(proxbased_refuses_to_start_without_a_pki PROPERTIES
  PASS_REGULAR_EXPRESSION "proxbased: error: DDS Security refuses start: dds.security.pki: /nonexistent/pki: no such folder")
set_tests_properties(proxbased_links_only_the_product proxbase_tools_link_no_simulator
  proxbased_refuses_to_start_without_a_pki
  PROPERTIES LABELS unit)

# The simulator-side command names stay as aliases of the tools: `proxbase demo` runs the
# proxbase-sim built beside it with the same arguments (not in the arm64 cross build: under
# qemu-user a program cannot exec another aarch64 program).
if(NOT CMAKE_CROSSCOMPILING)
add_test(NAME proxbase_demo_is_an_alias_of_proxbase_sim COMMAND proxbase demo --help)
set_tests_properties(proxbase_demo_is_an_alias_of_proxbase_sim PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "Usage: proxbase-sim demo")
add_test(NAME proxbase_train_is_an_alias_of_proxbase_lab COMMAND proxbase train --help)
set_tests_properties(proxbase_train_is_an_alias_of_proxbase_lab PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "Usage: proxbase-lab train")
endif()

# `proxbase config check`: every error with its key, exit 2; a valid file exits 0.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/broken_robot.yaml
  "limits:\n  max_sped: 0.3\n  max_speed: 5\nwatchdog:\n  dead_man: maybe\n")
add_test(NAME proxbase_config_check_names_every_bad_key
  COMMAND proxbase config check ${CMAKE_CURRENT_BINARY_DIR}/broken_robot.yaml)
set_tests_properties(proxbase_config_check_names_every_bad_key PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "key 'limits.max_sped': unknown key.*key 'limits.max_speed': 5 is out of range.*key 'watchdog.dead_man'.*3 error")
add_test(NAME proxbase_config_check_exits_2_on_a_bad_file
  COMMAND proxbase config check ${CMAKE_CURRENT_BINARY_DIR}/broken_robot.yaml)
set_tests_properties(proxbase_config_check_exits_2_on_a_bad_file PROPERTIES LABELS unit WILL_FAIL TRUE)
add_test(NAME proxbase_config_check_refuses_a_missing_pki_naming_the_key
  COMMAND proxbase config check ${CMAKE_SOURCE_DIR}/config/robot.yaml
          --set dds.security.pki=/nonexistent/pki)
set_tests_properties(proxbase_config_check_refuses_a_missing_pki_naming_the_key PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "key 'dds.security.pki': .*/nonexistent/pki")
add_test(NAME proxbase_config_check_accepts_the_committed_config
  COMMAND proxbase config check ${CMAKE_SOURCE_DIR}/config/robot.yaml --set dds.security=off)
set_tests_properties(proxbase_config_check_accepts_the_committed_config PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "config check: .*: ok \\(CAN vcan0")
add_test(NAME proxbase_config_get_reads_a_key_or_its_default
  COMMAND proxbase config get ${CMAKE_SOURCE_DIR}/config/robot.yaml can.bitrate)
set_tests_properties(proxbase_config_get_reads_a_key_or_its_default PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "^500000")
