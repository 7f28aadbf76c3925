# The compressed and quantized copies test_gltf_meshopt.c compares with their
# originals, made as a pipeline makes them before a bake: glTF-Transform's
# `meshopt` (level high: quantized, OCTAHEDRAL normals; level medium:
# quantized, no filters), `quantize` (KHR_mesh_quantization alone) and
# tools/node/meshopt-lossless.mjs (EXT_meshopt_compression over the float
# data, nothing else changed), and Debian's gltfpack (-c, -cc: quantized,
# filters).
#   cmake -DNODE=node -DGLTF_TRANSFORM=... -DLOSSLESS=... -DGLTFPACK=gltfpack -DCORNELL=... -DASSIMP=...
#         -DOUT=DIR -P meshopt_make.cmake
cmake_policy(SET CMP0054 NEW) # "GLTFPACK" below is a word, not the variable
file(MAKE_DIRECTORY ${OUT}/gltf)
set(BOX ${ASSIMP}/BoxTextured-glTF-Binary/BoxTextured.glb)
set(CYLINDER ${ASSIMP}/2CylinderEngine-glTF-Binary/2CylinderEngine.glb)
set(jobs
    "${GLTF_TRANSFORM}|meshopt|${CORNELL}|cornell-meshopt.glb"
    "${GLTF_TRANSFORM}|meshopt|--level|medium|${CORNELL}|cornell-meshopt-medium.glb"
    "${GLTF_TRANSFORM}|quantize|${CORNELL}|cornell-quantize.glb"
    "${LOSSLESS}|${CORNELL}|cornell-lossless.glb"
    "${LOSSLESS}|${CORNELL}|gltf/cornell-lossless.gltf"
    "${GLTF_TRANSFORM}|meshopt|${BOX}|box-meshopt.glb"
    "${GLTF_TRANSFORM}|quantize|${BOX}|box-quantize.glb"
    "${LOSSLESS}|${BOX}|box-lossless.glb"
    "${GLTF_TRANSFORM}|meshopt|${CYLINDER}|cylinder-meshopt.glb"
    "GLTFPACK|-c|-i|${CORNELL}|-o|cornell-gltfpack.glb"
    "GLTFPACK|-cc|-i|${CORNELL}|-o|cornell-gltfpack-cc.glb"
    "GLTFPACK|-c|-i|${BOX}|-o|box-gltfpack.glb")
foreach(job IN LISTS jobs)
  string(REPLACE "|" ";" args "${job}")
  list(POP_BACK args out)
  list(GET args 0 tool)
  if("${tool}" STREQUAL "GLTFPACK")
    list(REMOVE_AT args 0)
    set(cmd ${GLTFPACK} ${args} ${OUT}/${out})
  else()
    set(cmd ${NODE} ${args} ${OUT}/${out})
  endif()
  file(REMOVE ${OUT}/${out})
  execute_process(COMMAND ${cmd} RESULT_VARIABLE rc OUTPUT_VARIABLE o ERROR_VARIABLE e)
  if(NOT rc EQUAL 0 OR NOT EXISTS ${OUT}/${out})
    message(FATAL_ERROR "${cmd}: exit ${rc}\n${o}\n${e}")
  endif()
endforeach()
