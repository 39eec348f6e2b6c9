# The executables' shape: proxbased (the robot daemon) links the product only; it refuses to
# start without DDS Security credentials, naming what to do.
add_test(NAME proxbased_links_only_the_product
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/links_only_the_product.sh $<TARGET_FILE:proxbased>)
add_test(NAME proxbased_refuses_to_start_without_a_pki
  COMMAND $<TARGET_FILE:proxbased> --config ${CMAKE_SOURCE_DIR}/config/robot.yaml
          --set dds.security.pki=/nonexistent/pki)
set_tests_properties(proxbased_refuses_to_start_without_a_pki PROPERTIES
  PASS_REGULAR_EXPRESSION "proxbased: error: DDS Security refuses start: dds.security.pki: /nonexistent/pki: no such folder")
set_tests_properties(proxbased_links_only_the_product proxbased_refuses_to_start_without_a_pki
  PROPERTIES LABELS unit)
