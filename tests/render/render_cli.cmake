# `radm pathtrace` and `radm render` as a user runs them. Variables: RADM,
# IMGDIFF, SCENE (the built-in Cornell box), BAKE_REFERENCE (the stored image
# of its `radm bake --patches 600`), WORK (scratch folder), PART (pathtrace |
# render | gl).
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})

function(run want)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err
                  WORKING_DIRECTORY ${WORK})
  if(NOT rc EQUAL want)
    message(FATAL_ERROR "${ARGN}: exit ${rc}, expected ${want}\nstdout: ${out}\nstderr: ${err}")
  endif()
  set(OUT "${out}" PARENT_SCOPE)
  set(ERR "${err}" PARENT_SCOPE)
endfunction()

if(PART STREQUAL "pathtrace")
  # Same seed, same bytes, whatever the thread count.
  run(0 ${RADM} pathtrace ${SCENE} -o t1.exr --width 32 --height 24 --spp 4 --threads 1 --quiet)
  run(0 ${RADM} pathtrace ${SCENE} -o t2.exr --width 32 --height 24 --spp 4 --threads 2 --quiet)
  file(SHA256 ${WORK}/t1.exr h1)
  file(SHA256 ${WORK}/t2.exr h2)
  if(NOT h1 STREQUAL h2)
    message(FATAL_ERROR "pathtrace: 1 and 2 threads gave different EXR bytes")
  endif()
  run(0 ${RADM} pathtrace ${SCENE} -o t3.exr --width 32 --height 24 --spp 4 --seed 2 --quiet)
  file(SHA256 ${WORK}/t3.exr h3)
  if(h1 STREQUAL h3)
    message(FATAL_ERROR "pathtrace: --seed changed nothing")
  endif()
  # Readable, right size; the PNG is the same image tone-mapped.
  run(0 ${IMGDIFF} t1.exr t2.exr --size 32x24 --rms 0 --max 0)
  run(0 ${RADM} pathtrace ${SCENE} -o t1.png --width 32 --height 24 --spp 4 --json)
  # --json: one object, the noise measured by the two seeds.
  string(JSON noise GET "${OUT}" noise rel_rms)
  string(JSON spp GET "${OUT}" spp)
  run(0 ${IMGDIFF} t1.png t1.png --size 32x24)
  if(NOT spp EQUAL 4 OR noise LESS_EQUAL 0 OR noise GREATER 1)
    message(FATAL_ERROR "pathtrace --json: spp ${spp}, noise ${noise}: ${OUT}")
  endif()
  message(STATUS "pathtrace 32x24 at 4 spp: noise ${noise} relative RMS")
  # Usage errors and refusals.
  run(2 ${RADM} pathtrace ${SCENE} -o t.tiff)
  run(2 ${RADM} pathtrace ${SCENE})
  run(2 ${RADM} pathtrace ${SCENE} -o t.png --spp 0)
  run(1 ${RADM} pathtrace ${SCENE} -o t.png --camera 5)
  run(1 ${RADM} pathtrace ${WORK}/no-such.gltf -o t.png)
  if(NOT ERR MATCHES "no-such.gltf")
    message(FATAL_ERROR "the message does not name the file: ${ERR}")
  endif()
  run(1 ${RADM} pathtrace ${SCENE} -o ${WORK}/no-such-dir/t.png --quiet)
  if(NOT ERR MATCHES "no-such-dir/t.png")
    message(FATAL_ERROR "the message does not name the output: ${ERR}")
  endif()
endif()

if(PART STREQUAL "render" OR PART STREQUAL "gl")
  # An unbaked scene is refused, naming the file and what is missing.
  run(1 ${RADM} render ${SCENE} -o u.png)
  if(NOT ERR MATCHES "cornell.gltf" OR NOT ERR MATCHES "RADM_radiosity_transfer")
    message(FATAL_ERROR "render of an unbaked scene: unclear message: ${ERR}")
  endif()
  if(EXISTS ${WORK}/u.png)
    message(FATAL_ERROR "render wrote an image for an unbaked scene")
  endif()
  run(2 ${RADM} render ${SCENE} -o u.png --backend vulkan)
  run(0 ${RADM} bake ${SCENE} -o ${WORK}/cb.gltf --patches 600 --bounces 3 --quiet)
  run(0 ${RADM} render cb.gltf -o cpu.exr --width 64 --height 64 --json)
  string(JSON patches GET "${OUT}" patches)
  message(STATUS "render: ${patches} patches; ${OUT}")
endif()

if(PART STREQUAL "render")
  # Against the stored image (tests/data/render; see its README).
  run(0 ${IMGDIFF} cpu.exr ${BAKE_REFERENCE} --size 64x64 --rms 0.02 --max 0.3)
  message(STATUS "cpu vs stored: ${OUT}")
  # Smooth indirect light: on the back wall the indirect part (full minus
  # direct-only) has no voxel steps; without interpolation the same measure
  # sees them (so it can fail).
  run(0 ${RADM} render cb.gltf -o direct.exr --width 64 --height 64 --direct-only --quiet)
  run(0 ${RADM} render cb.gltf -o nearest.exr --width 64 --height 64 --nearest-patch --quiet)
  run(0 ${IMGDIFF} cpu.exr direct.exr --smooth 35,16,47,35 --max-jump 0.15)
  message(STATUS "indirect light on the back wall, interpolated: ${OUT}")
  run(1 ${IMGDIFF} nearest.exr direct.exr --smooth 35,16,47,35 --max-jump 0.15)
  message(STATUS "the same without interpolation: ${OUT}")
  # The irradiance volume (what radm_indirect.glsl samples) is trilinear:
  # continuous, with kinks at the voxel centres, so its largest second
  # difference on the back wall is about 0.19 (the patch interpolation's
  # 0.04, the nearest patch's 1.2): held under 0.3. Its image stays near the
  # patch interpolation's and the stored one.
  run(0 ${RADM} render cb.gltf -o volume.exr --width 64 --height 64 --indirect volume --quiet)
  run(0 ${IMGDIFF} volume.exr direct.exr --smooth 35,16,47,35 --max-jump 0.3)
  message(STATUS "indirect light on the back wall, volume: ${OUT}")
  run(0 ${IMGDIFF} volume.exr cpu.exr --size 64x64 --rms 0.03 --max 0.3)
  message(STATUS "volume vs patch interpolation: ${OUT}")
  run(0 ${IMGDIFF} volume.exr ${BAKE_REFERENCE} --size 64x64 --rms 0.03 --max 0.3)
  message(STATUS "volume vs stored: ${OUT}")
  run(2 ${RADM} render cb.gltf -o v.png --indirect voxels)
  run(2 ${RADM} render cb.gltf -o v.png --indirect volume --nearest-patch)
  run(2 ${RADM} render cb.gltf -o v.png --indirect gather --nearest-patch)
  # The final gather: the same light as the near field within the grain of
  # 256 rays a pixel (the box's light is mostly the patches' own, where the
  # two agree), and deterministic.
  run(0 ${RADM} render cb.gltf -o gather.exr --width 64 --height 64 --indirect gather --json)
  string(JSON ind GET "${OUT}" indirect)
  if(NOT ind STREQUAL "gather")
    message(FATAL_ERROR "render --indirect gather --json: indirect ${ind}")
  endif()
  run(0 ${IMGDIFF} gather.exr cpu.exr --size 64x64 --rms 0.05 --max 0.5)
  message(STATUS "final gather vs near field: ${OUT}")
  run(0 ${RADM} render cb.gltf -o gather2.exr --width 64 --height 64 --indirect gather --threads 1 --quiet)
  run(0 ${IMGDIFF} gather.exr gather2.exr --size 64x64 --rms 0 --max 0)
  run(0 ${RADM} render cb.gltf -o cpu.png --width 64 --height 64 --exposure 3 --quiet)
  run(0 ${IMGDIFF} cpu.png cpu.png --size 64x64)
  # Feed emission: the emitters' light reaches the surfaces through the
  # transfer only (blurred by the patches, from the emitter's voxel faces: at
  # 600 patches about 40% off per pixel, where feed direct takes the
  # emitters' light at each patch from the lamp itself; no per-pixel term,
  # so it is not counted twice): the image stays near the feed-direct one
  # (counting it twice would put it ~70% above).
  file(MAKE_DIRECTORY ${WORK}/bake)
  run(0 ${RADM} bake ${SCENE} -o ${WORK}/bake/cbe.gltf --patches 600 --bounces 3 --feed emission --quiet)
  run(0 ${RADM} render ${WORK}/bake/cbe.gltf -o ${WORK}/bake/cpu-e.exr --width 64 --height 64 --json)
  string(JSON feed GET "${OUT}" feed)
  if(NOT feed STREQUAL "emission")
    message(FATAL_ERROR "render --json: feed ${feed}, expected emission")
  endif()
  run(0 ${IMGDIFF} ${WORK}/bake/cpu-e.exr cpu.exr --size 64x64 --rms 0.5 --skip-above 0.5)
  message(STATUS "feed emission vs feed direct: ${OUT}")
  # A missing .radm is refused and named.
  file(RENAME ${WORK}/cb.radm ${WORK}/cb.radm.away)
  run(1 ${RADM} render cb.gltf -o m.png)
  if(NOT ERR MATCHES "cb.radm")
    message(FATAL_ERROR "render with the .radm missing: unclear message: ${ERR}")
  endif()
  # A damaged one too (cut in half).
  file(COPY_FILE ${WORK}/cb.radm.away ${WORK}/cb.radm)
  execute_process(COMMAND truncate -s 3000 ${WORK}/cb.radm)
  run(1 ${RADM} render cb.gltf -o m.png)
  if(NOT ERR MATCHES "cb.radm")
    message(FATAL_ERROR "render with a damaged .radm: unclear message: ${ERR}")
  endif()
  # The extension's checks, as validate makes them: a pair that validate
  # refuses is not rendered (each exit 1 naming the place, no image).
  file(REMOVE ${WORK}/cb.radm)
  file(RENAME ${WORK}/cb.radm.away ${WORK}/cb.radm)
  file(READ ${WORK}/cb.gltf doc)
  set(ext extensions RADM_radiosity_transfer)
  # each case: key|JSON value|what the message names
  foreach(case "sha256|\"0000000000000000000000000000000000000000000000000000000000000000\"|sha256"
                "byteLength|123|byteLength" "patchCount|0|patchCount" "patchCount|4294967296|patchCount"
                "voxelSize|0.5|voxelSize" "gridDims|[1,1,1]|gridDims" "nodes|[99]|nodes"
                "uri|\"/etc/hostname\"|uri" "uri|\"\"|uri" "uri|\"data:application/octet-stream,AAAA\"|uri")
    string(REGEX MATCH "^([^|]*)\\|(.*)\\|([^|]*)$" parsed "${case}")
    set(key "${CMAKE_MATCH_1}")
    set(value "${CMAKE_MATCH_2}")
    set(want "${CMAKE_MATCH_3}")
    string(JSON bad SET "${doc}" ${ext} ${key} "${value}")
    file(WRITE ${WORK}/bad.gltf "${bad}")
    file(REMOVE ${WORK}/bad.png)
    run(1 ${RADM} render bad.gltf -o bad.png --width 8 --height 8)
    if(NOT ERR MATCHES "bad.gltf" OR NOT ERR MATCHES "${want}" OR EXISTS ${WORK}/bad.png)
      message(FATAL_ERROR "render with ${key} = ${value}: want exit 1 naming ${want}, no image: ${ERR}")
    endif()
    run(1 ${RADM} validate bad.gltf)
  endforeach()
  message(STATUS "render refuses what validate refuses: ${ERR}")
  # The .radm of another bake beside this glTF.
  run(0 ${RADM} bake ${SCENE} -o ${WORK}/bake/other.gltf --patches 300 --bounces 3 --quiet)
  file(COPY_FILE ${WORK}/bake/other.radm ${WORK}/cb.radm ONLY_IF_DIFFERENT)
  run(1 ${RADM} render cb.gltf -o bad.png --width 8 --height 8)
  if(NOT ERR MATCHES "sha256|byteLength")
    message(FATAL_ERROR "render with another bake's .radm: ${ERR}")
  endif()
endif()

if(PART STREQUAL "gl")
  # --backend gl shades the indirect light exactly as an engine's shader
  # does: radm_indirect() (the installed include) on the GPU at each
  # sub-pixel's point and normal. It matches the CPU path (radm_volume_sample
  # at the same points) to the GL's half floats and BC1 rule.
  run(0 ${RADM} render cb.gltf -o gl.exr --width 64 --height 64 --backend gl --json)
  message(STATUS "gl: ${OUT}")
  string(JSON indirect GET "${OUT}" indirect)
  if(NOT indirect STREQUAL "volume")
    message(FATAL_ERROR "render --backend gl: indirect ${indirect}, expected volume (the shader's path)")
  endif()
  run(0 ${RADM} render cb.gltf -o cpuv.exr --width 64 --height 64 --indirect volume --quiet)
  run(0 ${IMGDIFF} gl.exr cpuv.exr --size 64x64 --rms 1e-3 --max 5e-3)
  message(STATUS "gl radm_indirect vs cpu radm_volume_sample: ${OUT}")
  # The patch interpolation on either runtime: only the solve differs.
  run(0 ${RADM} render cb.gltf -o glp.exr --width 64 --height 64 --backend gl --indirect patches --quiet)
  run(0 ${IMGDIFF} glp.exr cpu.exr --size 64x64 --rms 1e-3 --max 5e-3)
  message(STATUS "gl vs cpu, patch interpolation: ${OUT}")
  run(2 ${RADM} render cb.gltf -o n.exr --backend gl --nearest-patch)
  # Against the path tracer: the GL path's indirect light, block by block,
  # on a bake fine enough for the transfer itself to hold (at 600 patches
  # the transfer misses a fifth of the light in the corners, which the
  # patch interpolation's near-field gather makes up; at 2400 the volume is
  # within 1% on the mean, 8% block RMS; the file encoded for the mesa
  # rule llvmpipe follows, so GL and CPU agree to half-float rounding).
  run(0 ${RADM} bake ${SCENE} -o ${WORK}/fine.gltf --patches 2400 --decoder mesa --quiet)
  run(0 ${RADM} compare fine.gltf -o cmp --backend gl --width 64 --height 64 --spp 64 --block 8 --json --quiet)
  message(STATUS "gl radm_indirect vs radm pathtrace: ${OUT}")
  string(JSON backend GET "${OUT}" backend)
  string(JSON ratio GET "${OUT}" mean_indirect_ratio)
  string(JSON ind_rms GET "${OUT}" indirect_block_rel_rms)
  if(NOT backend STREQUAL "gl" OR ratio LESS 0.9 OR ratio GREATER 1.1 OR ind_rms GREATER 0.12)
    message(FATAL_ERROR "gl vs pathtrace: backend ${backend}, mean indirect ratio ${ratio}, "
                        "indirect block RMS ${ind_rms} (want 0.9..1.1 and under 0.12)")
  endif()
  run(0 ${RADM} render fine.gltf -o fine-cpu.exr --width 64 --height 64 --indirect volume --quiet)
  run(0 ${IMGDIFF} cmp/render.exr fine-cpu.exr --size 64x64 --rms 2e-4 --max 2e-3)
  message(STATUS "gl vs cpu, same rule: ${OUT}")
  run(0 ${RADM} bake ${SCENE} -o ${WORK}/bk.gltf --patches 600 --bounces inf --quiet)
  run(0 ${RADM} render bk.gltf -o bk-cpu.exr --width 64 --height 64 --indirect volume --quiet)
  run(0 ${RADM} render bk.gltf -o bk-gl.exr --width 64 --height 64 --backend gl --quiet)
  run(0 ${IMGDIFF} bk-gl.exr bk-cpu.exr --size 64x64 --rms 1e-3 --max 5e-3)
  message(STATUS "radm bake --bounces inf: gl vs cpu: ${OUT}")
endif()
