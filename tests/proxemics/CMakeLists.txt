# One gtest binary per *_test.cpp in this folder (picked up by glob); all link limit_malloc so
# any of them may use AllocationGuard.
file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
set(libs proxbase_proxemics_rt proxbase_limit_malloc)
foreach(lib proxbase_proxemics_learn proxbase_personalize)
  if(TARGET ${lib})
    list(APPEND libs ${lib})
  endif()
endforeach()
foreach(src ${test_sources})
  get_filename_component(name ${src} NAME_WE)
  proxbase_add_unit_test(${name} SOURCES ${src} LIBS ${libs})
endforeach()
