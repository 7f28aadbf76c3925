# radm_gl_context: the headless EGL context of the tools and the tests (the
# runtime library never makes contexts: engines pass their own
# getProcAddress). Its include folder holds gl_context.h alone.
add_library(radm_gl_context STATIC gl_context.c)
target_include_directories(radm_gl_context PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(radm_gl_context PUBLIC radm_container PkgConfig::EGL)
radm_defaults(radm_gl_context)
