# The runtime an engine links, in two libraries over the container library:
#   radm_runtime     (libradm_runtime):    the CPU path and the direct-light helper
#   radm_runtime_gl  (libradm_runtime_gl): the OpenGL 3.3 path; GL comes from
#                    the getProcAddress the engine passes, so it links no GL library
# Each is shared with a soname by default (RADM_SHARED_LIBS) and needs only a C
# compiler.
# What both runtimes share (the allocator helpers, the finite check, the
# volume's face lists): one private object library compiled into each,
# exported by neither (hidden visibility, radm/export.h).
add_library(radm_runtime_shared OBJECT src/shared.c src/volume_faces.c)
target_link_libraries(radm_runtime_shared PRIVATE radm_container)
set_target_properties(radm_runtime_shared PROPERTIES POSITION_INDEPENDENT_CODE ON C_VISIBILITY_PRESET hidden)
target_include_directories(radm_runtime_shared PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(radm_runtime_shared PRIVATE RADM_BUILDING_LIBRARY)
radm_defaults(radm_runtime_shared)

radm_installed_library(radm_runtime runtime src/runtime.c src/direct.c src/volume.c
                       $<TARGET_OBJECTS:radm_runtime_shared>)
target_include_directories(radm_runtime PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(radm_runtime PUBLIC radm_container PRIVATE Threads::Threads m)
install(FILES include/radm/runtime.h include/radm/light.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/radm)

if(RADM_BUILD_GL)
  # radm_indirect.glsl, installed for shaders to include and compiled in as
  # a string (radm_gl_indirect_glsl): one source for both.
  file(READ include/radm/radm_indirect.glsl _radm_glsl)
  string(REPLACE "\\" "\\\\" _radm_glsl "${_radm_glsl}")
  string(REPLACE "\"" "\\\"" _radm_glsl "${_radm_glsl}")
  string(REPLACE "\n" "\\n\"\n    \"" _radm_glsl "${_radm_glsl}")
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/generated/indirect_glsl.h.tmp
       "/* Generated from runtime/include/radm/radm_indirect.glsl by runtime/CMakeLists.txt. */\n"
       "static const char radm_indirect_glsl_source[] =\n    \"${_radm_glsl}\";\n")
  configure_file(${CMAKE_CURRENT_BINARY_DIR}/generated/indirect_glsl.h.tmp
                 ${CMAKE_CURRENT_BINARY_DIR}/generated/indirect_glsl.h COPYONLY)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS include/radm/radm_indirect.glsl)
  radm_installed_library(radm_runtime_gl runtime_gl src/runtime_gl.c $<TARGET_OBJECTS:radm_runtime_shared>)
  target_include_directories(radm_runtime_gl PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
  target_include_directories(radm_runtime_gl PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(radm_runtime_gl PUBLIC radm_container PRIVATE m)
  target_include_directories(radm_runtime_gl PRIVATE ${RADM_GLCOREARB_INCLUDE_DIR})
  install(FILES include/radm/runtime_gl.h include/radm/radm_indirect.glsl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/radm)
endif()
