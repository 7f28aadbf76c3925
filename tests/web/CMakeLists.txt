# The browser runtime (runtime/web) and its viewer (examples/web):
#   web_reader: the JavaScript .radm reader (radm-reader.js) against the C library, entry for
#     entry, on every golden file of tests/data/radm and the two baked fixtures (node --test
#     web_reader.test.mjs; radm_test_web_ref dump gives the C side); also the embedded GLSL
#     include against the installed one.
#   web_browser: headless Chromium (Debian's chromium, driven by playwright-core from
#     tools/node) opens examples/web on a baked Cornell box: the WebGL 2 radiosity per patch
#     against the CPU runtime's for the same direct light, a screenshot of the indirect light
#     against `radm render` (a plain bake and one with --receivers 2), a corrupted .radm shown as
#     an error (web_browser.mjs).
# Both need node and tools/node's packages; the browser test also /usr/bin/chromium. Under
# CI=true a missing one fails the test with the hint, elsewhere the test is Skipped
# (tests/harness/require.sh).
if(NOT TARGET radm_tool OR NOT TARGET radm_render OR NOT TARGET radm_image)
  return()
endif()
add_executable(radm_test_web_ref web_ref.c)
target_link_libraries(radm_test_web_ref PRIVATE radm_render radm_gltf radm_scene radm_image radm_runtime
                      radm_container m)
radm_defaults(radm_test_web_ref)

find_program(RADM_NODE node)
if(NOT RADM_NODE)
  set(RADM_NODE node) # require.sh reports it missing at test time
endif()
set(WEB_MODULES ${PROJECT_SOURCE_DIR}/tools/node/node_modules)
set(WEB_HINT "run bash scripts/setup.sh (Debian nodejs + npm, npm ci in tools/node: three, playwright-core)")
set(WEB_BROWSER_HINT "run bash scripts/setup.sh (Debian's chromium package: apt-get install chromium)")
set(RADM_CHROMIUM /usr/bin/chromium CACHE FILEPATH "the Chromium the browser test drives (Debian's chromium)")

add_test(NAME web_reader
         COMMAND sh ${PROJECT_SOURCE_DIR}/tests/harness/require.sh -c ${RADM_NODE} "${WEB_HINT}"
                 -p ${WEB_MODULES}/three/package.json "${WEB_HINT}" --
                 ${CMAKE_COMMAND} -E env RADM_WEB_REF=$<TARGET_FILE:radm_test_web_ref>
                 RADM_TEST_DATA=${RADM_TEST_DATA} RADM_SOURCE_ROOT=${PROJECT_SOURCE_DIR}
                 RADM_FIXTURES=${RADM_FIXTURE_DIR} WORK=${CMAKE_CURRENT_BINARY_DIR}/reader
                 ${RADM_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/web_reader.test.mjs)
set_tests_properties(web_reader PROPERTIES LABELS web SKIP_RETURN_CODE 77 TIMEOUT 600
                     FIXTURES_REQUIRED "cornell_baked;cornell_small")

add_test(NAME web_browser
         COMMAND sh ${PROJECT_SOURCE_DIR}/tests/harness/require.sh -c ${RADM_NODE} "${WEB_HINT}"
                 -p ${WEB_MODULES}/playwright-core/package.json "${WEB_HINT}"
                 -p ${WEB_MODULES}/three/package.json "${WEB_HINT}"
                 -p ${RADM_CHROMIUM} "${WEB_BROWSER_HINT}" --
                 ${RADM_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/web_browser.mjs
                 --radm $<TARGET_FILE:radm_tool> --ref $<TARGET_FILE:radm_test_web_ref>
                 --chromium ${RADM_CHROMIUM} --root ${PROJECT_SOURCE_DIR}
                 --cornell ${PROJECT_SOURCE_DIR}/examples/cornell/cornell.gltf
                 --work ${CMAKE_CURRENT_BINARY_DIR}/browser)
set_tests_properties(web_browser PROPERTIES LABELS web SKIP_RETURN_CODE 77 TIMEOUT 900)
