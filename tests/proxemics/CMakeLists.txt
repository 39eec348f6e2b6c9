# One gtest binary per test file; all link limit_malloc so any of them may use AllocationGuard.
foreach(test comfort_predictor_test engine_test engine_kernels_test engine_trainer_agreement_test
        evaluate_test
        features_test model_file_test model_swap_test predict_line_test savitzky_golay_test
        socnav1_loader_test trainer_test)
  proxbase_add_unit_test(${test} SOURCES ${test}.cpp LIBS proxbase_proxemics_rt
    proxbase_limit_malloc proxbase_learn proxbase_personalize)
endforeach()
# The engine's tests instantiate a small network of their own: they see the kernels' private
# headers (the product's other code sees engine.hpp only).
target_include_directories(engine_test PRIVATE ${CMAKE_SOURCE_DIR}/proxemics_rt/src)

# arm64 (cross build, ctest under qemu-aarch64-static): the discovered cases run on qemu's default
# CPU model ("max": NEON and the dot product); these two runs name the kernel sets they must find
# (engine_kernels_test), once as that CPU and once as a Cortex-A57 (ARMv8.0: NEON, no dot product,
# so int8 requests fall back to fp32 and the int8 tests skip), the whole engine_test included.
if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
  add_test(NAME engine_kernels_qemu_cpu_max COMMAND engine_kernels_test)
  set_tests_properties(engine_kernels_qemu_cpu_max PROPERTIES LABELS unit
    ENVIRONMENT "QEMU_CPU=max;PROXBASE_EXPECT_KERNELS=portable,neon,int8,no-avx2+fma,no-avx512")
  add_test(NAME engine_kernels_qemu_cpu_cortex_a57 COMMAND engine_kernels_test)
  add_test(NAME engine_test_qemu_cpu_cortex_a57 COMMAND engine_test)
  set_tests_properties(engine_kernels_qemu_cpu_cortex_a57 engine_test_qemu_cpu_cortex_a57
    PROPERTIES LABELS unit
    ENVIRONMENT "QEMU_CPU=cortex-a57;PROXBASE_EXPECT_KERNELS=portable,neon,no-int8")
endif()
