# hil_sim: targets are added here by the module's owner.
# Simulated person / population model lives in person/ (its own library).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/person/CMakeLists.txt)
  add_subdirectory(person)
endif()
