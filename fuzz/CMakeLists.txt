# fuzz/: libFuzzer harnesses, one executable per *_fuzz.cpp. Configured only with
# -DPROXBASE_FUZZ=ON and clang (the top-level CMakeLists.txt then adds the instrumentation to
# every target); scripts/fuzz.sh builds them in build-fuzz/ and runs each on fuzz/corpus/<name>/.
# `cmake --build build-fuzz` builds exactly these and what they link (the modules are added
# EXCLUDE_FROM_ALL).
# proxbase_add_fuzzer(<name> LIBS ...): <name>.cpp linked with libFuzzer's main.
function(proxbase_add_fuzzer name)
  cmake_parse_arguments(arg "" "" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  proxbase_target_warnings(${name})
  target_link_libraries(${name} PRIVATE ${arg_LIBS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${name} PRIVATE PROXBASE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endfunction()

# The SocNav1 parser and the predict line are two files of proxbase_learn; the rest of
# that library (trainer, evaluation: Eigen-heavy) is not needed here and would be most of the
# instrumented build's time on 2 cores, so the two are compiled on their own.
add_library(proxbase_fuzz_learn STATIC
  ${CMAKE_SOURCE_DIR}/learning/train/socnav1.cpp
  ${CMAKE_SOURCE_DIR}/learning/train/predict_line.cpp)
target_include_directories(proxbase_fuzz_learn PUBLIC ${CMAKE_SOURCE_DIR}/learning/train/include)
target_link_libraries(proxbase_fuzz_learn PUBLIC proxbase_proxemics_rt nlohmann_json::nlohmann_json)
target_compile_definitions(proxbase_fuzz_learn PUBLIC
  PROXBASE_DEFAULT_SOCNAV1_DIR="${PROXBASE_SOCNAV1_DIR}")
proxbase_target_warnings(proxbase_fuzz_learn)

# The companion's message schema and HTTP policy are two files of proxbase_companion, which links
# the session, personalisation and daemon libraries (the whole project); they need only
# nlohmann_json, Boost headers (Beast) and libcrypto (certificate_hosts), so they are compiled
# on their own too.
add_library(proxbase_fuzz_companion STATIC
  ${CMAKE_SOURCE_DIR}/companion/src/messages.cpp
  ${CMAKE_SOURCE_DIR}/companion/src/http_policy.cpp)
target_include_directories(proxbase_fuzz_companion PUBLIC ${CMAKE_SOURCE_DIR}/companion/include)
target_link_libraries(proxbase_fuzz_companion PUBLIC nlohmann_json::nlohmann_json Boost::boost
  OpenSSL::Crypto)
proxbase_target_warnings(proxbase_fuzz_companion)

proxbase_add_fuzzer(canopen_codec_fuzz LIBS proxbase_firmware_if)
proxbase_add_fuzzer(cia402_drive_fuzz LIBS proxbase_firmware_if)
proxbase_add_fuzzer(candump_fuzz LIBS proxbase_firmware_if)
proxbase_add_fuzzer(model_file_fuzz LIBS proxbase_proxemics_rt)
proxbase_add_fuzzer(robot_config_fuzz LIBS proxbase_control_config)
proxbase_add_fuzzer(socnav1_fuzz LIBS proxbase_fuzz_learn)
proxbase_add_fuzzer(predict_line_fuzz LIBS proxbase_fuzz_learn)
proxbase_add_fuzzer(companion_message_fuzz LIBS proxbase_fuzz_companion)
proxbase_add_fuzzer(companion_web_fuzz LIBS proxbase_fuzz_companion)
