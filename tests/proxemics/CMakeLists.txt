# One gtest binary per test file; all link limit_malloc so any of them may use AllocationGuard.
foreach(test comfort_predictor_test engine_test engine_trainer_agreement_test evaluate_test
        features_test model_file_test model_swap_test predict_line_test savitzky_golay_test
        socnav1_loader_test trainer_test)
  proxbase_add_unit_test(${test} SOURCES ${test}.cpp LIBS proxbase_proxemics_rt
    proxbase_limit_malloc proxbase_learn proxbase_personalize)
endforeach()
# The engine's tests instantiate a small network of their own: they see the kernels' private
# headers (the product's other code sees engine.hpp only).
target_include_directories(engine_test PRIVATE ${CMAKE_SOURCE_DIR}/proxemics_rt/src)
