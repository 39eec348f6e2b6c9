# The social-force baseline (learning/baseline/): the model, the GA fit, the parameter file.
proxbase_add_unit_test(proxbase_baseline_test SOURCES social_force_test.cpp
  LIBS proxbase_baseline proxbase_learn proxbase_proxemics_rt)
