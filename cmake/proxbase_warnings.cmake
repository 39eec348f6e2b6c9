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
  target_compile_definitions(${target} PUBLIC PROXBASE_RT_AVAILABLE=1)
endfunction()
