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
          "proxbase::session::run_session" "proxbase::hil_sim" "the simulator")
add_test(NAME proxbased_refuses_to_start_without_a_pki
  COMMAND $<TARGET_FILE:proxbased> --config ${CMAKE_SOURCE_DIR}/config/robot.yaml
          --set dds.security.pki=/nonexistent/pki)
set_tests_properties(proxbased_refuses_to_start_without_a_pki PROPERTIES
  PASS_REGULAR_EXPRESSION "proxbased: error: DDS Security refuses start: dds.security.pki: /nonexistent/pki: no such folder")
set_tests_properties(proxbased_links_only_the_product proxbase_tools_link_no_simulator
  proxbased_refuses_to_start_without_a_pki
  PROPERTIES LABELS unit)

# The simulator-side command names stay as aliases of the tools: `proxbase demo` runs the
# proxbase-sim built beside it with the same arguments.
add_test(NAME proxbase_demo_is_an_alias_of_proxbase_sim COMMAND $<TARGET_FILE:proxbase> demo --help)
set_tests_properties(proxbase_demo_is_an_alias_of_proxbase_sim PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "Usage: proxbase-sim demo")
