# proxbase_sim_study: the personalisation study run on simulated people — protocol (ATL and RS
# training sets, validation, test), population, the in-process trial source, report and chart.
# The HIL trial source (sessions against the daemon over DDS) is in ../scenario.
add_library(proxbase_sim_study STATIC study.cpp study_chart.cpp)
target_include_directories(proxbase_sim_study PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(proxbase_sim_study PUBLIC proxbase_personalize proxbase_learn
  proxbase_sim_person nlohmann_json::nlohmann_json)
proxbase_target_warnings(proxbase_sim_study)
proxbase_sim_target(proxbase_sim_study)
