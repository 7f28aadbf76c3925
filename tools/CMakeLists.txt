add_subdirectory(radm)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/scenegen/scenegen.c)
  add_subdirectory(scenegen)
endif()
