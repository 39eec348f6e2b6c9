# companion: the person's side of the robot (non-RT, product): the tablet app's web server
# (Boost.Beast HTTPS + WebSocket), pairing, the fail-safe link, and the preference session run
# for the tablet (learning/session: one implementation with `proxbase session`).
find_path(PROXBASE_QRENCODE_INCLUDE qrencode.h)
find_library(PROXBASE_QRENCODE_LIB qrencode)
if(NOT PROXBASE_QRENCODE_INCLUDE OR NOT PROXBASE_QRENCODE_LIB)
  message(FATAL_ERROR "libqrencode not found: install libqrencode-dev (scripts/install_deps.sh)")
endif()

add_library(proxbase_companion STATIC
  src/companion.cpp src/http_policy.cpp src/messages.cpp src/pairing.cpp src/qr_svg.cpp src/web_server.cpp)
target_include_directories(proxbase_companion PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${PROXBASE_QRENCODE_INCLUDE})
target_link_libraries(proxbase_companion PUBLIC proxbase_session proxbase_personalize
  proxbase_daemon proxbase_pki Boost::boost OpenSSL::SSL OpenSSL::Crypto Threads::Threads
  nlohmann_json::nlohmann_json PRIVATE ${PROXBASE_QRENCODE_LIB})
target_compile_definitions(proxbase_companion PUBLIC
  PROXBASE_COMPANION_WEB_ROOT="${CMAKE_CURRENT_SOURCE_DIR}/web")
proxbase_target_warnings(proxbase_companion)
proxbase_product_target(proxbase_companion)
