# The virtual -> physical mapping (learning/mapping): KDE and GP against closed-form cases, the
# store -> estimates path, and leave-one-person-out on a synthetic population.
foreach(test kde_test gp_test vp_mapping_test)
  proxbase_add_unit_test(mapping_${test} SOURCES ${test}.cpp LIBS proxbase_mapping
    proxbase_personalize)
endforeach()
