# radm_gl: the runtime an engine links. CPU path and OpenGL 3.3 path; uses
# the container library and GL (through a getProcAddress the engine passes)
# and nothing else.
file(GLOB RADM_RUNTIME_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.c)
if(RADM_RUNTIME_SOURCES)
  add_library(radm_gl ${RADM_RUNTIME_SOURCES})
  target_include_directories(radm_gl PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(radm_gl PUBLIC radm PRIVATE Threads::Threads m)
  target_include_directories(radm_gl PRIVATE ${RADM_GLCOREARB_INCLUDE_DIR})
  radm_defaults(radm_gl)
  install(TARGETS radm_gl EXPORT radmTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY include/radm DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endif()
