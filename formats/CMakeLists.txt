add_subdirectory(radm)   # the .radm container library: libc only
if(RADM_BUILD_TOOLS)
  add_subdirectory(gltf) # glTF import/export shim (tinygltf, Draco, OpenImageIO)
  add_subdirectory(image) # PNG (OpenImageIO shim) and EXR (OpenEXR) images
endif()
