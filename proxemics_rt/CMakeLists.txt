# proxemics_rt: three libraries, each with its explicit source list.
#   proxbase_proxemics_rt    (src/)          features, model file, fixed-memory engine, predictor.
#                                            RT path: never links the two below.
#   proxbase_proxemics_learn (learn/)        SocNav1 loader, trainer, search, evaluation (non-RT).
#   proxbase_personalize     (personalize/)  preference store, samplers, outlier removal,
#                                            fine-tuning (non-RT).
add_library(proxbase_proxemics_rt STATIC
  src/comfort_predictor.cpp src/engine.cpp src/features.cpp src/model_file.cpp
  src/savitzky_golay.cpp)
target_include_directories(proxbase_proxemics_rt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(proxbase_proxemics_rt PUBLIC Eigen3::Eigen)
target_compile_options(proxbase_proxemics_rt PRIVATE -O3)
proxbase_target_warnings(proxbase_proxemics_rt)
proxbase_rt_target(proxbase_proxemics_rt)
set_property(GLOBAL APPEND PROPERTY PROXBASE_APP_LIBRARIES proxbase_proxemics_rt)

add_library(proxbase_proxemics_learn STATIC
  learn/evaluate.cpp learn/predict_line.cpp learn/socnav1.cpp learn/trainer.cpp)
target_include_directories(proxbase_proxemics_learn PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/learn/include)
target_link_libraries(proxbase_proxemics_learn PUBLIC proxbase_proxemics_rt Eigen3::Eigen
  nlohmann_json::nlohmann_json)
target_compile_options(proxbase_proxemics_learn PRIVATE -O3)
target_compile_definitions(proxbase_proxemics_learn PUBLIC
  PROXBASE_DEFAULT_SOCNAV1_DIR="${PROXBASE_SOCNAV1_DIR}")
proxbase_target_warnings(proxbase_proxemics_learn)
set_property(GLOBAL APPEND PROPERTY PROXBASE_APP_LIBRARIES proxbase_proxemics_learn)

add_library(proxbase_personalize STATIC
  personalize/fine_tune.cpp personalize/isolation_forest.cpp personalize/labels.cpp
  personalize/offline_model.cpp personalize/personalize.cpp personalize/preference_store.cpp
  personalize/questions.cpp personalize/samplers.cpp personalize/scenario.cpp
  personalize/session.cpp personalize/sha256.cpp personalize/stats.cpp personalize/study.cpp
  personalize/study_chart.cpp)
target_include_directories(proxbase_personalize PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/personalize/include)
target_link_libraries(proxbase_personalize PUBLIC proxbase_proxemics_learn proxbase_proxemics_rt
  SQLite::SQLite3 Boost::boost nlohmann_json::nlohmann_json)
# session.cpp talks to the daemon over DDS (proxbase_comms is defined later; linked by name).
target_link_libraries(proxbase_personalize PUBLIC proxbase_comms)
proxbase_target_warnings(proxbase_personalize)
set_property(GLOBAL APPEND PROPERTY PROXBASE_APP_LIBRARIES proxbase_personalize)
