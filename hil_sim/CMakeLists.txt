# hil_sim: simulated CiA 402 drives on (v)CAN, base kinematics, fault injection. Test/simulation
# code only: the RT libraries and the robot daemon never link proxbase_hil_sim (see README.md).
add_library(proxbase_hil_sim STATIC
  src/drive_object_dictionary.cpp
  src/simulated_drive.cpp
  src/diff_drive_base.cpp
  src/sim_command.cpp
  src/drive_simulator.cpp
  src/sim_bus.cpp
)
target_include_directories(proxbase_hil_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(proxbase_hil_sim PUBLIC proxbase_firmware_if proxbase_common PRIVATE nlohmann_json::nlohmann_json Threads::Threads)
proxbase_target_warnings(proxbase_hil_sim)
proxbase_sim_target(proxbase_hil_sim)

# Simulated person / population model lives in person/ (its own library).
add_subdirectory(person)

# The simulator process (not linked into the proxbase executable: it is a separate process).
add_executable(proxbase_hil_sim_process src/main.cpp)
set_target_properties(proxbase_hil_sim_process PROPERTIES OUTPUT_NAME proxbase_hil_sim)
target_link_libraries(proxbase_hil_sim_process PRIVATE proxbase_hil_sim CLI11::CLI11)
proxbase_target_warnings(proxbase_hil_sim_process)
proxbase_sim_target(proxbase_hil_sim_process)

# The personalisation study (protocol, population, report, chart) lives in study/: it simulates
# people, so it is simulator code even though it runs the product's learning libraries.
add_subdirectory(study)

# Whole-process HIL scenarios (the demo, the rig, the HIL study, the fault campaign) live in
# scenario/ (their own libraries).
add_subdirectory(scenario)
