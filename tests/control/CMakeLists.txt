# control: controller on a ramp + lag plant, stop latch, watchdogs, odometry, RT loop, config,
# and the zero-allocation check of the controller path.
proxbase_add_unit_test(control_approach_controller_test
  SOURCES approach_controller_test.cpp LIBS proxbase_control_rt)
proxbase_add_unit_test(control_stop_latch_test SOURCES stop_latch_test.cpp LIBS proxbase_control_rt)
proxbase_add_unit_test(control_watchdogs_test SOURCES watchdogs_test.cpp LIBS proxbase_control_rt)
proxbase_add_unit_test(control_odometry_test SOURCES odometry_test.cpp LIBS proxbase_control_rt)
proxbase_add_unit_test(control_rt_loop_test SOURCES rt_loop_test.cpp LIBS proxbase_control_rt)
proxbase_add_unit_test(control_allocation_test
  SOURCES allocation_test.cpp LIBS proxbase_control_rt proxbase_limit_malloc)
proxbase_add_unit_test(control_config_test SOURCES config_test.cpp LIBS proxbase_control_config)
proxbase_add_unit_test(control_drive_eds_test SOURCES drive_eds_test.cpp LIBS proxbase_control_config)
