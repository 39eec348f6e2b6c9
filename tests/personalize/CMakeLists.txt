# One gtest binary per test file; all link limit_malloc so any of them may use AllocationGuard.
foreach(test bearing_correction_test fine_tune_test isolation_forest_test labels_test offline_model_test personalize_test
        preference_store_test questions_test reaction_time_test samplers_test session_test
        simulated_person_test study_chart_test study_test)
  proxbase_add_unit_test(${test} SOURCES ${test}.cpp LIBS proxbase_proxemics_rt
    proxbase_limit_malloc proxbase_learn proxbase_personalize proxbase_session proxbase_sim_person
    proxbase_sim_study)
endforeach()

# Experiment program (not a test, not run by ctest): comfort-distance choices measured on a
# development population and in the study (docs/personalization.md).
add_executable(personalize_comfort_experiment comfort_experiment.cpp)
proxbase_target_warnings(personalize_comfort_experiment)
target_link_libraries(personalize_comfort_experiment PRIVATE proxbase_personalize
  proxbase_sim_person proxbase_sim_study proxbase_learn)
target_compile_definitions(personalize_comfort_experiment PRIVATE
  PROXBASE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# The store's migration test also runs `proxbase person check` on a migrated store.
target_compile_definitions(preference_store_test PRIVATE PROXBASE_CLI="$<TARGET_FILE:proxbase>")
add_dependencies(preference_store_test proxbase)
