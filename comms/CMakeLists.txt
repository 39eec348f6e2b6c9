# comms: Cyclone DDS interface (docs/design.md §7).
#   proxbase_comms_idl  idlc-generated C for comms/idl/*.idl, compiled as C (STATIC).
#   proxbase_comms      C++ wrappers over the Cyclone C API (Participant, Writer<T>, Reader<T>,
#                       QoS profiles, liveliness monitor) + header-only RT hand-off (mailbox.hpp).
#   proxbase_comms_mailbox  header-only RT hand-off (mailbox/): the one part the RT thread uses.
set(idl_dir ${CMAKE_CURRENT_SOURCE_DIR}/idl)
idlc_generate(TARGET proxbase_comms_idl_gen
  FILES ${idl_dir}/builtin_interfaces.idl ${idl_dir}/proxbase_msgs.idl
  INCLUDES ${idl_dir}
  DEFAULT_EXTENSIBILITY final)

# idlc_generate gives an INTERFACE library whose sources would be compiled into every consumer
# (and as C++ there, which fails on compound literals): compile them once, as C, here.
get_target_property(idl_outputs proxbase_comms_idl_gen INTERFACE_SOURCES)
set(idl_sources ${idl_outputs})
list(FILTER idl_sources INCLUDE REGEX "\\.c$")
add_library(proxbase_comms_idl STATIC ${idl_sources})
set_source_files_properties(${idl_outputs} PROPERTIES GENERATED TRUE)
set_source_files_properties(${idl_sources} PROPERTIES LANGUAGE C)
add_dependencies(proxbase_comms_idl proxbase_comms_idl_gen_generate)
target_include_directories(proxbase_comms_idl PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(proxbase_comms_idl PUBLIC CycloneDDS::ddsc)
set_target_properties(proxbase_comms_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The wait-free RT hand-off (header-only, no DDS): the only part of comms the RT core links.
add_library(proxbase_comms_mailbox INTERFACE)
target_include_directories(proxbase_comms_mailbox INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/mailbox/include)
proxbase_rt_target(proxbase_comms_mailbox)

add_library(proxbase_comms STATIC
  src/config.cpp src/endpoint.cpp src/liveliness_monitor.cpp src/openssl_handles.cpp
  src/participant.cpp src/security.cpp src/stop_publisher.cpp)
target_include_directories(proxbase_comms PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(proxbase_comms PUBLIC proxbase_comms_idl proxbase_comms_mailbox
  CycloneDDS::ddsc Threads::Threads OpenSSL::Crypto PRIVATE proxbase_install_paths)
# Cyclone's DDS Security plugins (authentication, access control, crypto), loaded at run time by
# path from each secured participant's QoS. Debian ships them in libddsc0debian/.
find_library(PROXBASE_DDS_SECURITY_AUTH_LIB dds_security_auth
  PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libddsc0debian NO_DEFAULT_PATH)
find_library(PROXBASE_DDS_SECURITY_AUTH_LIB dds_security_auth)
if(NOT PROXBASE_DDS_SECURITY_AUTH_LIB)
  message(FATAL_ERROR "Cyclone DDS security plugins (libdds_security_auth.so) not found: "
                      "install libddsc0debian (scripts/install_deps.sh)")
endif()
get_filename_component(PROXBASE_DDS_SECURITY_LIB_DIR ${PROXBASE_DDS_SECURITY_AUTH_LIB} DIRECTORY)
target_compile_definitions(proxbase_comms PRIVATE
  PROXBASE_DDS_SECURITY_LIB_DIR="${PROXBASE_DDS_SECURITY_LIB_DIR}")
proxbase_target_warnings(proxbase_comms)
proxbase_product_target(proxbase_comms)
add_subdirectory(pki)
