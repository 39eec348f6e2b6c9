# learning: the non-RT libraries that make and adapt models. None of them is linked by an RT
# target (checked at configure time); none includes a simulator header.
#   proxbase_learn        (train/)        SocNav1 loader, trainer, random search, evaluation.
#   proxbase_personalize  (personalize/)  preference store (SQLite), labels from stops, bearing
#                                         samplers, Isolation Forest, output-layer fine-tuning.
#   proxbase_mapping      (mapping/)      virtual -> physical stop mapping: KDE modes, a GP.
#   proxbase_session      (session/)      the preference-session client: runs trials against the
#                                         daemon over DDS and records them in the store.
#   proxbase_baseline     (baseline/)     the social-force baseline the network is compared with,
#                                         fitted by a genetic algorithm (pagmo2).
add_library(proxbase_learn STATIC
  train/evaluate.cpp train/predict_line.cpp train/socnav1.cpp train/trainer.cpp)
target_include_directories(proxbase_learn PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/train/include)
target_link_libraries(proxbase_learn PUBLIC proxbase_proxemics_rt Eigen3::Eigen
  nlohmann_json::nlohmann_json)
target_compile_options(proxbase_learn PRIVATE -O3)
target_compile_definitions(proxbase_learn PUBLIC
  PROXBASE_DEFAULT_SOCNAV1_DIR="${PROXBASE_SOCNAV1_DIR}")
proxbase_target_warnings(proxbase_learn)
proxbase_product_target(proxbase_learn)

# proxbase_gp (mapping/gp, kde): the one GP and KDE, on Eigen (no Debian package has a C++ KDE
# or GP worth depending on); the virtual -> physical mapping and the personal model's bearing
# correction use it.
add_library(proxbase_gp STATIC mapping/gp.cpp mapping/kde.cpp)
target_include_directories(proxbase_gp PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/mapping/include)
target_link_libraries(proxbase_gp PUBLIC Eigen3::Eigen)
proxbase_target_warnings(proxbase_gp)
proxbase_product_target(proxbase_gp)

add_library(proxbase_personalize STATIC
  personalize/fine_tune.cpp personalize/isolation_forest.cpp personalize/labels.cpp
  personalize/offline_model.cpp personalize/personalize.cpp personalize/preference_store.cpp
  personalize/reaction_time.cpp personalize/bearing_correction.cpp
  personalize/questions.cpp personalize/samplers.cpp personalize/scenario.cpp
  personalize/sha256.cpp personalize/stats.cpp)
target_include_directories(proxbase_personalize PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/personalize/include)
target_link_libraries(proxbase_personalize PUBLIC proxbase_learn proxbase_proxemics_rt proxbase_gp
  SQLite::SQLite3 Boost::boost nlohmann_json::nlohmann_json)
proxbase_target_warnings(proxbase_personalize)
proxbase_product_target(proxbase_personalize)

add_library(proxbase_session STATIC session/session.cpp)
target_include_directories(proxbase_session PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/session/include)
target_link_libraries(proxbase_session PUBLIC proxbase_personalize proxbase_comms)
proxbase_target_warnings(proxbase_session)
proxbase_product_target(proxbase_session)

# proxbase_mapping (mapping/): virtual -> physical stop-distance mapping, a Gaussian KDE mode per
# person, bearing bin and condition and a rational-quadratic GP across people, on Eigen (no
# Debian package has a C++ KDE or GP worth depending on). Runs on a person's real store.
add_library(proxbase_mapping STATIC mapping/vp_mapping.cpp)
target_include_directories(proxbase_mapping PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/mapping/include)
target_link_libraries(proxbase_mapping PUBLIC proxbase_personalize proxbase_gp Eigen3::Eigen
  PRIVATE nlohmann_json::nlohmann_json)
proxbase_target_warnings(proxbase_mapping)
proxbase_product_target(proxbase_mapping)
# The social-force baseline (pagmo2's GA); a subfolder because it is the only user of pagmo.
add_subdirectory(baseline)
