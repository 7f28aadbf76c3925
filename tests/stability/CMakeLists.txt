# The stability suite: `radm bake` on stiff and extreme
# scenes, end to end through the command (stability.py; docs/STABILITY.md has
# the cases and the measured numbers).
if(NOT TARGET radm_tool OR NOT TARGET radm_scenegen OR NOT TARGET radm_test_imgdiff)
  return()
endif()

set(STABILITY_CMD ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/stability.py
    --radm $<TARGET_FILE:radm_tool> --scenegen $<TARGET_FILE:radm_scenegen>
    --imgdiff $<TARGET_FILE:radm_test_imgdiff>)

# Over ~15 s on the 2-core machine (Release: scale 15 s, light 13 s) is
# labelled slow (the sanitizer pass skips it); the others take 2-10 s.
set(STABILITY_CASES stiff-0.9 stiff-0.99 stiff-0.999 scale light near degenerate tiny nolight sealed
    black near-emissive scenegen-emission)
set(STABILITY_SLOW scale light)

foreach(case ${STABILITY_CASES})
  add_test(NAME stability_${case}
           COMMAND ${STABILITY_CMD} --work ${CMAKE_CURRENT_BINARY_DIR}/${case} ${case})
  set(labels stability)
  if(case IN_LIST STABILITY_SLOW)
    list(APPEND labels slow)
  endif()
  set_tests_properties(stability_${case} PROPERTIES LABELS "${labels}" TIMEOUT 300)
endforeach()
