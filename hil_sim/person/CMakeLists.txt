# Simulated people (DESIGN §6): the population model of preferred approach
# distances and the VirtualUser that decides when to press Stop. Pure C++ (no I/O), so the
# in-process study, the HIL simulator and the DDS-driven session can all use it.
add_library(proxbase_sim_person STATIC
  simulated_person.cpp)
target_include_directories(proxbase_sim_person PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
proxbase_target_warnings(proxbase_sim_person)
set_property(GLOBAL APPEND PROPERTY PROXBASE_APP_LIBRARIES proxbase_sim_person)

# The in-process study (proxemics_rt/personalize/study.cpp, same owner) runs these simulated
# people; linking here keeps proxemics_rt/CMakeLists.txt untouched (proxemics_rt is configured
# first, so the target exists).
target_link_libraries(proxbase_personalize PUBLIC proxbase_sim_person)
