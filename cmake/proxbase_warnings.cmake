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
  target_compile_definitions(${target} PUBLIC PROXBASE_RT_AVAILABLE=1)
endfunction()

# proxbase_check_rt_targets(): run once every target exists (end of the top-level file). Fails
# the configure step when an RT target links, directly or through others, a project target that
# is not RT (imported third-party targets such as Eigen3::Eigen and Threads::Threads are allowed:
# which of their functions RT code may call is the allocation tests' business).
function(proxbase_check_rt_targets)
  get_property(rt_targets GLOBAL PROPERTY PROXBASE_RT_TARGETS)
  foreach(rt ${rt_targets})
    set(queue ${rt})
    set(seen)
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
        get_target_property(dep_rt ${dep} PROXBASE_RT)
        if(NOT dep_rt)
          message(FATAL_ERROR "RT target ${rt} links non-RT target ${dep} (through ${current}): "
                              "RT code may only link RT targets")
        endif()
        list(APPEND queue ${dep})
      endforeach()
    endwhile()
  endforeach()
endfunction()
