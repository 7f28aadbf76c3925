# Settings for the project's own targets only (never global flags): call
# radm_defaults(target) on every target defined here. Warnings on (errors with
# RADM_WERROR); POSIX 2008 interfaces (clock_gettime, mmap, fsync) visible
# under strict C11.
function(radm_defaults target)
  target_compile_definitions(${target} PRIVATE _POSIX_C_SOURCE=200809L)
  if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE
      -Wall -Wextra -Wshadow -Wpointer-arith -Wformat=2 -Wundef
      $<$<COMPILE_LANGUAGE:C>:-Wstrict-prototypes -Wmissing-prototypes>)
    if(RADM_WERROR)
      target_compile_options(${target} PRIVATE -Werror)
    endif()
  endif()
endfunction()
