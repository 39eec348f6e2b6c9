# One gtest binary per *_test.cpp in this folder; all link limit_malloc so any of them may use
# AllocationGuard.
if(NOT TARGET proxbase_proxemics_rt)
  return()
endif()
proxbase_add_unit_tests_per_file(LIBS proxbase_proxemics_rt proxbase_limit_malloc
  proxbase_proxemics_learn proxbase_personalize proxbase_sim_person)
