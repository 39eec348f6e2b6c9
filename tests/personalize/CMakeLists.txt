# One gtest binary per *_test.cpp in this folder; all link limit_malloc so any of them may use
# AllocationGuard.
if(NOT TARGET proxbase_proxemics_rt)
  return()
endif()
proxbase_add_unit_tests_per_file(LIBS proxbase_proxemics_rt proxbase_limit_malloc
  proxbase_proxemics_learn proxbase_personalize proxbase_sim_person)

# Experiment program (not a test, not run by ctest): comfort-distance choices measured on a
# development population and in the study (docs/personalization.md).
if(TARGET proxbase_personalize)
  add_executable(personalize_comfort_experiment comfort_experiment.cpp)
  proxbase_target_warnings(personalize_comfort_experiment)
  target_link_libraries(personalize_comfort_experiment PRIVATE proxbase_personalize
    proxbase_sim_person proxbase_proxemics_learn)
  target_compile_definitions(personalize_comfort_experiment PRIVATE
    PROXBASE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()
