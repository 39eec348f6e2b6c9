# proxbase_pki: provisioning of the DDS Security PKI (`proxbase security`). Not linked by the
# daemon: the robot only reads a PKI (comms/security.hpp).
add_library(proxbase_pki STATIC pki.cpp)
target_include_directories(proxbase_pki PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(proxbase_pki PUBLIC proxbase_comms PRIVATE OpenSSL::Crypto)
proxbase_target_warnings(proxbase_pki)
proxbase_product_target(proxbase_pki)
