# The executables. Each cmd_*.cpp registers its subcommands (command_registry.hpp); main.cpp
# is the same for the command executables, named by PROXBASE_PROGRAM.
#   On the robot (the Debian package, packaging/):
#   proxbased      the robot daemon alone: the RT core, DDS and the configuration, nothing else
#                  (tests/app checks that no simulator, training or preference-store symbol is in it).
#   proxbase       the tools a robot's operator runs: run (the daemon, as `proxbased`), config,
#                  person, predict, session, personalize, mapping, radius, security.
#   proxbase-companion  the tablet companion service (companion/): the app, pairing, sessions.
#   Not on a robot (the build tree; `proxbase <command>` reaches them by alias, sibling_alias.cpp):
#   proxbase-lab   model making on SocNav1: train, search, eval, model, atl-domain, baseline.
#   proxbase-sim   the simulator side: demo, drive-demo, rig, study, faults (simulated drives and
#                  people).
# sd_notify (Type=notify readiness, the service watchdog) for the daemon's systemd unit.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PROXBASE_SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

add_executable(proxbased proxbased.cpp daemon_main.cpp)
target_include_directories(proxbased PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(proxbased PRIVATE proxbase_daemon CLI11::CLI11 PkgConfig::PROXBASE_SYSTEMD)
proxbase_target_warnings(proxbased)
proxbase_product_target(proxbased)

add_executable(proxbase main.cpp dds_flags.cpp daemon_main.cpp sibling_alias.cpp
  cmd_config.cpp cmd_drives.cpp cmd_mapping.cpp cmd_person.cpp cmd_personalize.cpp cmd_predict.cpp cmd_radius.cpp cmd_run.cpp
  cmd_security.cpp cmd_session.cpp)
target_include_directories(proxbase PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(proxbase PRIVATE proxbase_daemon proxbase_learn proxbase_mapping proxbase_personalize
  proxbase_session proxbase_pki CLI11::CLI11 nlohmann_json::nlohmann_json
  PkgConfig::PROXBASE_SYSTEMD)
target_compile_definitions(proxbase PRIVATE PROXBASE_PROGRAM="proxbase"
  PROXBASE_PROGRAM_ABOUT="proxbase: the tools of a person-aware approach controller for a CiA 402 differential-drive base"
  PROXBASE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
proxbase_target_warnings(proxbase)
proxbase_product_target(proxbase)

add_executable(proxbase-lab main.cpp cmd_model.cpp cmd_atl_domain.cpp cmd_baseline.cpp)
target_include_directories(proxbase-lab PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(proxbase-lab PRIVATE proxbase_learn proxbase_personalize proxbase_baseline CLI11::CLI11
  nlohmann_json::nlohmann_json)
target_compile_definitions(proxbase-lab PRIVATE PROXBASE_PROGRAM="proxbase-lab"
  PROXBASE_PROGRAM_ABOUT="proxbase-lab: making proxemics models on SocNav1: train, search, eval, model files, the ATL training domain, the social-force baseline"
  PROXBASE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
proxbase_target_warnings(proxbase-lab)
proxbase_product_target(proxbase-lab)

add_executable(proxbase-companion proxbase_companion.cpp)
target_link_libraries(proxbase-companion PRIVATE proxbase_companion CLI11::CLI11 PkgConfig::PROXBASE_SYSTEMD)
target_compile_definitions(proxbase-companion PRIVATE PROXBASE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
proxbase_target_warnings(proxbase-companion)
proxbase_product_target(proxbase-companion)

add_executable(proxbase-sim main.cpp cmd_demo.cpp cmd_drive_demo.cpp cmd_faults.cpp cmd_rig.cpp
  cmd_study.cpp)
target_include_directories(proxbase-sim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(proxbase-sim PRIVATE proxbase_study_hil proxbase_sim_study
  proxbase_sim_scenario proxbase_learn proxbase_baseline proxbase_daemon CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(proxbase-sim PRIVATE PROXBASE_PROGRAM="proxbase-sim"
  PROXBASE_PROGRAM_ABOUT="proxbase-sim: the hardware-in-the-loop simulator side of proxbase: simulated drives on vcan, simulated people"
  PROXBASE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
proxbase_target_warnings(proxbase-sim)
proxbase_sim_target(proxbase-sim)
# The simulator-side commands start the drive simulator and the daemon as child processes.
add_dependencies(proxbase-sim proxbase_hil_sim_process proxbased)
# `proxbase demo`, `proxbase train` etc. forward to the siblings (sibling_alias.cpp): build them
# with the tools.
add_dependencies(proxbase proxbase-sim proxbase-lab)
