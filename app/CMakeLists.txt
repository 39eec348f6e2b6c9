# The `proxbase` executable. Each cmd_*.cpp registers its subcommands (see command_registry.hpp).
file(GLOB command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(proxbase main.cpp dds_flags.cpp ${command_sources})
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
if(TARGET proxbase_hil_sim_process)
  add_dependencies(proxbase proxbase_hil_sim_process)
endif()
