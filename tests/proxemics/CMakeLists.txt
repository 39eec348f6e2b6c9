# One gtest binary per test file; all link limit_malloc so any of them may use AllocationGuard.
foreach(test comfort_predictor_test engine_test engine_trainer_agreement_test evaluate_test
        features_test model_file_test model_swap_test predict_line_test savitzky_golay_test
        socnav1_loader_test trainer_test)
  proxbase_add_unit_test(${test} SOURCES ${test}.cpp LIBS proxbase_proxemics_rt
    proxbase_limit_malloc proxbase_proxemics_learn proxbase_personalize)
endforeach()
