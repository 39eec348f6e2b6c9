# The `proxbase` executable. Each cmd_*.cpp registers its subcommands (see command_registry.hpp).
add_executable(proxbase main.cpp dds_flags.cpp daemon_main.cpp
  cmd_demo.cpp cmd_drive_demo.cpp cmd_faults.cpp cmd_model.cpp cmd_personalize.cpp
  cmd_predict.cpp cmd_radius.cpp cmd_rig.cpp cmd_run.cpp cmd_security.cpp cmd_session.cpp
  cmd_study.cpp)
proxbase_target_warnings(proxbase)
target_include_directories(proxbase PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(proxbase PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json)
# Link every module library that exists (modules add themselves to PROXBASE_APP_LIBRARIES).
get_property(app_libs GLOBAL PROPERTY PROXBASE_APP_LIBRARIES)
target_link_libraries(proxbase PRIVATE ${app_libs})
target_compile_definitions(proxbase PRIVATE
  PROXBASE_DEFAULT_SOCNAV1_DIR="${PROXBASE_SOCNAV1_DIR}"
  PROXBASE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# `proxbase demo` / `drive-demo` start the drive simulator as a child process: build it with the app.
add_dependencies(proxbase proxbase_hil_sim_process proxbased)

# proxbased: the robot daemon alone. Its link line is the product's RT stack and DDS, nothing
# else; tests/app checks that no simulator, training or preference-store symbol is in it.
add_executable(proxbased proxbased.cpp daemon_main.cpp)
target_include_directories(proxbased PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(proxbased PRIVATE proxbase_daemon CLI11::CLI11)
proxbase_target_warnings(proxbased)
