# `radm info --json` on BoxTextured.glb: 12 triangles, 1 material, no
# lights, bounds -0.5..0.5, not baked.
execute_process(COMMAND ${RADM} info ${FILE} --json RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "exit ${rc}: ${err}")
endif()
string(JSON tri GET "${out}" triangles)
string(JSON mat GET "${out}" materials)
string(JSON lights GET "${out}" lights)
string(JSON minx GET "${out}" bounds min 0)
string(JSON maxz GET "${out}" bounds max 2)
string(JSON radm TYPE "${out}" radm)
if(NOT tri EQUAL 12 OR NOT mat EQUAL 1 OR NOT lights EQUAL 0 OR NOT minx EQUAL -0.5 OR NOT maxz EQUAL 0.5
   OR NOT radm STREQUAL "NULL")
  message(FATAL_ERROR "unexpected: ${out}")
endif()
