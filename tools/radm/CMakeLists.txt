# The one command line, `radm`. Each subcommand lives in its own cmd_NAME.c
# and defines `const radm_command radm_cmd_NAME`; the table in main.c is
# generated from this list (in the order `radm --help` shows them), so adding
# a subcommand is its file and one word here.
set(RADM_COMMANDS bake bench compare demo info pathtrace render report validate view)
set(RADM_CMD_SOURCES "")
set(RADM_CMD_DECLS "")
set(RADM_CMD_ENTRIES "")
foreach(name ${RADM_COMMANDS})
  list(APPEND RADM_CMD_SOURCES cmd_${name}.c)
  string(APPEND RADM_CMD_DECLS "extern const radm_command radm_cmd_${name};\n")
  string(APPEND RADM_CMD_ENTRIES "    &radm_cmd_${name},\n")
endforeach()
configure_file(commands.inc.in ${CMAKE_CURRENT_BINARY_DIR}/commands.inc @ONLY)
# The lean radm's own commands (main.c, RADM_LEAN).
set(RADM_CMD_DECLS "extern const radm_command radm_cmd_info;\nextern const radm_command radm_cmd_validate;\n")
set(RADM_CMD_ENTRIES "    &radm_cmd_info,\n    &radm_cmd_validate,\n")
configure_file(commands.inc.in ${CMAKE_CURRENT_BINARY_DIR}/lean/commands_lean.inc @ONLY)

add_library(radm_cli STATIC cli.c json.c progress.c)
target_include_directories(radm_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(radm_cli PUBLIC radm_container)
radm_defaults(radm_cli)

# The tool's own modules: the scene options of the commands that read glTF
# the glTF halves of info/validate, and the GL side of `radm view` (view_gl.c).
set(RADM_TOOL_EXTRA cli_scene.c gltf_cli.c view_gl.c)
# The tool, as radm-full and, with MPI, once more as radm-mpi: the same
# sources with RADM_WITH_MPI, which `radm bake --distributed` runs in its
# place (cmd_bake.c), so radm-full never loads MPI. Both are installed in
# libexec/radm/, found from bin/radm (radm_cli_exec_helper).
function(radm_tool_target target output)
  add_executable(${target} main.c ${RADM_CMD_SOURCES} ${RADM_TOOL_EXTRA})
  set_target_properties(${target} PROPERTIES OUTPUT_NAME ${output})
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
  # What every command needs: the container, the scene model and the glTF
  # importer and writer, the bake, the CPU runtime, the renderer, the
  # report, images, the synthetic files of `radm bench`.
  target_link_libraries(${target} PRIVATE radm_cli radm_container radm_scene radm_gltf radm_bake radm_runtime
                        radm_render radm_report radm_image radm_synth m)
  # The GL commands (render/compare --backend gl, view, report's GL rows):
  # the GL runtime, the headless EGL context and GLFW's window. A tree
  # configured with RADM_BUILD_GL=OFF (scripts/fuzz.sh builds only the fuzz
  # targets in one) has no radm-full to build.
  if(TARGET radm_runtime_gl)
    target_link_libraries(${target} PRIVATE radm_runtime_gl radm_gl_context PkgConfig::GLFW)
  endif()
  target_compile_definitions(${target} PRIVATE RADM_HAVE_GLTF_CLI=1)
  # `radm demo` (cmd_demo.c): the built-in scene in the source tree (the
  # build tree's; an installed one finds share/radm/ from its own path)
  target_compile_definitions(${target} PRIVATE RADM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  radm_defaults(${target})
  install(TARGETS ${target} RUNTIME DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/radm)
endfunction()
radm_tool_target(radm_full radm-full)
# the built-in scene `radm demo` runs on, with its attribution
install(FILES ${PROJECT_SOURCE_DIR}/examples/cornell/cornell.gltf ${PROJECT_SOURCE_DIR}/examples/cornell/cornell.bin
              ${PROJECT_SOURCE_DIR}/examples/cornell/README.md
        DESTINATION ${CMAKE_INSTALL_DATADIR}/radm/examples/cornell)
if(TARGET radm_distributed)
  radm_tool_target(radm_mpi radm-mpi)
  target_compile_definitions(radm_mpi PRIVATE RADM_WITH_MPI=1)
  target_link_libraries(radm_mpi PRIVATE radm_distributed)
endif()

# radm itself, lean: validate and info of .radm files on the container
# library alone (a pipeline runs them per asset: a handful of shared
# libraries instead of hundreds); everything else runs radm-full.
add_executable(radm_tool main.c cmd_info.c cmd_validate.c)
set_target_properties(radm_tool PROPERTIES OUTPUT_NAME radm)
target_include_directories(radm_tool PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/lean)
target_compile_definitions(radm_tool PRIVATE RADM_LEAN=1)
target_link_libraries(radm_tool PRIVATE radm_cli radm_container m)
radm_defaults(radm_tool)
add_dependencies(radm_tool radm_full)
if(TARGET radm_mpi)
  add_dependencies(radm_tool radm_mpi)
endif()
install(TARGETS radm_tool RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
