# proxbase_target_warnings(<target>): the project's warning set, -Werror when PROXBASE_WERROR.
function(proxbase_target_warnings target)
  target_compile_options(${target} PRIVATE
    $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
      -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual>
    $<$<COMPILE_LANGUAGE:C>:-Wall -Wextra>)
  if(PROXBASE_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# proxbase_rt_target(<target>): marks a target as real-time path code. RT code is built without
# exceptions' unwinding tables being relied on for control flow and must not link non-RT targets.
function(proxbase_rt_target target)
  set_property(TARGET ${target} PROPERTY PROXBASE_RT ON)
  set_property(GLOBAL APPEND PROPERTY PROXBASE_RT_TARGETS ${target})
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY")
    target_compile_definitions(${target} INTERFACE PROXBASE_RT_AVAILABLE=1)
  else()
    target_compile_definitions(${target} PUBLIC PROXBASE_RT_AVAILABLE=1)
  endif()
endfunction()

# proxbase_product_target(<target>) / proxbase_sim_target(<target>): what ships on the robot and
# what only simulates it (drives, people, the study, the rig). A product target never links a
# simulator target.
function(proxbase_product_target target)
  set_property(GLOBAL APPEND PROPERTY PROXBASE_PRODUCT_TARGETS ${target})
endfunction()
function(proxbase_sim_target target)
  set_property(TARGET ${target} PROPERTY PROXBASE_SIM ON)
endfunction()

# _proxbase_linked_targets(<target> <out>): every project target <target> links, directly or
# through others, as "dep|through" pairs (imported third-party targets are left out).
function(_proxbase_linked_targets root out)
  set(queue ${root})
  set(seen)
  set(found)
  while(queue)
    list(POP_FRONT queue current)
    if(current IN_LIST seen)
      continue()
    endif()
    list(APPEND seen ${current})
    get_target_property(deps ${current} LINK_LIBRARIES)
    get_target_property(interface_deps ${current} INTERFACE_LINK_LIBRARIES)
    foreach(dep ${deps} ${interface_deps})
      if(NOT TARGET ${dep})
        continue()
      endif()
      get_target_property(imported ${dep} IMPORTED)
      if(imported)
        continue()
      endif()
      list(APPEND found "${dep}|${current}")
      list(APPEND queue ${dep})
    endforeach()
  endwhile()
  set(${out} ${found} PARENT_SCOPE)
endfunction()

# proxbase_check_architecture(): run once every target exists (end of the top-level file). Fails
# the configure step when an RT target links a project target that is not RT (third-party targets
# such as Eigen3::Eigen and Threads::Threads are allowed: which of their functions RT code may
# call is the allocation tests' business), or when a product target links a simulator target.
function(proxbase_check_architecture)
  get_property(rt_targets GLOBAL PROPERTY PROXBASE_RT_TARGETS)
  foreach(rt ${rt_targets})
    _proxbase_linked_targets(${rt} linked)
    foreach(pair ${linked})
      string(REPLACE "|" ";" pair ${pair})
      list(GET pair 0 dep)
      list(GET pair 1 through)
      get_target_property(dep_rt ${dep} PROXBASE_RT)
      if(NOT dep_rt)
        message(FATAL_ERROR "RT target ${rt} links non-RT target ${dep} (through ${through}): "
                            "RT code may only link RT targets")
      endif()
    endforeach()
  endforeach()
  get_property(product_targets GLOBAL PROPERTY PROXBASE_PRODUCT_TARGETS)
  foreach(product ${rt_targets} ${product_targets})
    _proxbase_linked_targets(${product} linked)
    foreach(pair ${linked})
      string(REPLACE "|" ";" pair ${pair})
      list(GET pair 0 dep)
      list(GET pair 1 through)
      get_target_property(dep_sim ${dep} PROXBASE_SIM)
      if(dep_sim)
        message(FATAL_ERROR "product target ${product} links simulator target ${dep} (through "
                            "${through}): the robot's code may not depend on the simulator")
      endif()
    endforeach()
  endforeach()
endfunction()
