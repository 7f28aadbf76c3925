# radm_image: image files for the tools. EXR through OpenEXR's C API
# (OpenEXRCore); PNG writing and any reading through a thin C++ shim around
# OpenImageIO. C header, no C++ types across it.
add_library(radm_image STATIC src/image.c src/exr_write.c src/oiio_shim.cpp)
target_include_directories(radm_image PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The C API lives in OpenEXRCore; OpenEXR::OpenEXR alone leaves it to
# transitive linking, which the linker refuses (DSO missing).
if(TARGET OpenEXR::OpenEXRCore)
  set(RADM_EXR_CORE OpenEXR::OpenEXRCore)
else()
  set(RADM_EXR_CORE OpenEXR::OpenEXR)
endif()
target_link_libraries(radm_image PUBLIC radm_container PRIVATE ${RADM_EXR_CORE} PkgConfig::OIIO m)
radm_defaults(radm_image)
