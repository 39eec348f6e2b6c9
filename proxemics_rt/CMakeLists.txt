# proxemics_rt: three libraries, sources picked up by folder so each owner adds files freely.
#   proxbase_proxemics_rt    (src/)          features, model file, fixed-memory engine, predictor.
#                                            RT path: never links the two below.
#   proxbase_proxemics_learn (learn/)        SocNav1 loader, trainer, search, evaluation (non-RT).
#   proxbase_personalize     (personalize/)  preference store, samplers, outlier removal,
#                                            fine-tuning (non-RT).
file(GLOB rt_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(NOT rt_sources)
  return()  # nothing written yet
endif()
add_library(proxbase_proxemics_rt STATIC ${rt_sources})
target_include_directories(proxbase_proxemics_rt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(proxbase_proxemics_rt PUBLIC Eigen3::Eigen)
target_compile_options(proxbase_proxemics_rt PRIVATE -O3)
proxbase_target_warnings(proxbase_proxemics_rt)
proxbase_rt_target(proxbase_proxemics_rt)
set_property(GLOBAL APPEND PROPERTY PROXBASE_APP_LIBRARIES proxbase_proxemics_rt)

file(GLOB learn_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/learn/*.cpp)
if(learn_sources)
  add_library(proxbase_proxemics_learn STATIC ${learn_sources})
  target_include_directories(proxbase_proxemics_learn PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/learn/include)
  target_link_libraries(proxbase_proxemics_learn PUBLIC proxbase_proxemics_rt Eigen3::Eigen
    nlohmann_json::nlohmann_json)
  target_compile_options(proxbase_proxemics_learn PRIVATE -O3)
  target_compile_definitions(proxbase_proxemics_learn PUBLIC
    PROXBASE_DEFAULT_SOCNAV1_DIR="${PROXBASE_SOCNAV1_DIR}")
  proxbase_target_warnings(proxbase_proxemics_learn)
  set_property(GLOBAL APPEND PROPERTY PROXBASE_APP_LIBRARIES proxbase_proxemics_learn)
endif()

file(GLOB personalize_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/personalize/*.cpp)
if(personalize_sources)
  add_library(proxbase_personalize STATIC ${personalize_sources})
  target_include_directories(proxbase_personalize PUBLIC
    ${CMAKE_CURRENT_SOURCE_DIR}/personalize/include)
  target_link_libraries(proxbase_personalize PUBLIC proxbase_proxemics_learn proxbase_proxemics_rt
    SQLite::SQLite3 Boost::boost nlohmann_json::nlohmann_json)
  # session.cpp talks to the daemon over DDS (proxbase_comms is defined later; linked by name).
  target_link_libraries(proxbase_personalize PUBLIC proxbase_comms)
  proxbase_target_warnings(proxbase_personalize)
  set_property(GLOBAL APPEND PROPERTY PROXBASE_APP_LIBRARIES proxbase_personalize)
endif()
