# Simulated people (docs/design.md §6): the population model of preferred approach
# distances and the VirtualUser that decides when to press Stop. Pure C++ (no I/O), so the
# in-process study, the HIL simulator and the DDS-driven session can all use it.
add_library(proxbase_sim_person STATIC
  simulated_person.cpp)
target_include_directories(proxbase_sim_person PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
proxbase_target_warnings(proxbase_sim_person)
proxbase_sim_target(proxbase_sim_person)
