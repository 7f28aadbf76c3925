# Settings for the project's own targets only (never global flags): call
# radm_defaults(target) on every target defined here. Warnings on (errors with
# RADM_WERROR); POSIX 2008 interfaces (clock_gettime, mmap, fsync) visible
# under strict C11.
function(radm_defaults target)
  target_compile_definitions(${target} PRIVATE _POSIX_C_SOURCE=200809L)
  # common/radm_common.h: the clock, the thread-count rule, vector products
  # (header-only, private to the build, never installed).
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/common)
  if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE
      -Wall -Wextra -Wshadow -Wpointer-arith -Wformat=2 -Wundef
      $<$<COMPILE_LANGUAGE:C>:-Wstrict-prototypes -Wmissing-prototypes>)
    if(RADM_WERROR)
      target_compile_options(${target} PRIVATE -Werror)
    endif()
  endif()
endfunction()

# radm_installed_library(target export_name sources...): one of the libraries
# an engine links (container, runtime, runtime_gl): shared with a soname
# (RADM_SHARED_LIBS, the default) or static, the alias radm::export_name for
# add_subdirectory users and the same name in the installed CMake package.
# The soname carries major.minor while the major version is 0 (no ABI promise
# across 0.x minors), the major alone from 1.0 on.
function(radm_installed_library target export_name)
  if(RADM_SHARED_LIBS)
    add_library(${target} SHARED ${ARGN})
  else()
    add_library(${target} STATIC ${ARGN})
  endif()
  add_library(radm::${export_name} ALIAS ${target})
  if(PROJECT_VERSION_MAJOR EQUAL 0)
    set(so ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
  else()
    set(so ${PROJECT_VERSION_MAJOR})
  endif()
  # Only the RADM_API declarations of the installed headers are exported
  # (radm/export.h; tests/install checks it against nm).
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${export_name}
                        VERSION ${PROJECT_VERSION} SOVERSION ${so}
                        C_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  target_compile_definitions(${target} PRIVATE RADM_BUILDING_LIBRARY)
  radm_defaults(${target})
  install(TARGETS ${target} EXPORT radmTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()
