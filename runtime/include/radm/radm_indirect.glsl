// radm_indirect.glsl: the indirect irradiance of a baked scene at any world
// position and normal, from the GL runtime's irradiance volume (radm/runtime_gl.h).
// Paste it into a GLSL >= 330 shader (or read it from radm_gl_indirect_glsl()),
// bind with radm_gl_volume_bind(gl, program, first_unit, &err) after each
// radm_gl_solve, and multiply by the surface's own albedo:
//
//     vec3 indirect = albedo * radm_indirect(world_position, world_normal);
//
// Three texture fetches: the face directions the normal points along, each
// filtered trilinearly by the texture unit over the 8 voxel centres around
// the point with the coverage folded in (rgb is irradiance * coverage, a the
// coverage), so voxels without a face there do not darken the surface and the
// far side of a thin wall (faces pointing the other way) does not leak in.
// A direction whose filtered coverage is under 1/64 (only far corners of the
// 8 have a face: texture units filter with 8-bit weights, whose rounding
// would decide alone) drops out, its weight going to the others.
// radm_volume_sample (radm/runtime.h) computes the same on the CPU.
uniform sampler3D radm_volume_px; // faces facing +x
uniform sampler3D radm_volume_nx; // -x
uniform sampler3D radm_volume_py; // +y
uniform sampler3D radm_volume_ny; // -y
uniform sampler3D radm_volume_pz; // +z
uniform sampler3D radm_volume_nz; // -z
uniform vec3 radm_volume_origin;  // the voxel grid's corner, metres
uniform vec3 radm_volume_extent;  // the grid's size, metres (dims * voxel size)

vec3 radm_indirect(vec3 world_position, vec3 world_normal)
{
    vec3 uvw = (world_position - radm_volume_origin) / radm_volume_extent;
    float len2 = dot(world_normal, world_normal);
    if (len2 <= 0.0) return vec3(0.0);
    vec3 n = world_normal / sqrt(len2);
    vec3 w = n * n;
    vec4 sx = n.x < 0.0 ? texture(radm_volume_nx, uvw) : texture(radm_volume_px, uvw);
    vec4 sy = n.y < 0.0 ? texture(radm_volume_ny, uvw) : texture(radm_volume_py, uvw);
    vec4 sz = n.z < 0.0 ? texture(radm_volume_nz, uvw) : texture(radm_volume_pz, uvw);
    vec3 acc = vec3(0.0);
    float ws = 0.0;
    const float cmin = 1.0 / 64.0;
    if (w.x > 0.0 && sx.a >= cmin) { acc += w.x * sx.rgb / sx.a; ws += w.x; }
    if (w.y > 0.0 && sy.a >= cmin) { acc += w.y * sy.rgb / sy.a; ws += w.y; }
    if (w.z > 0.0 && sz.a >= cmin) { acc += w.z * sz.rgb / sz.a; ws += w.z; }
    return ws > 0.0 ? acc / ws : vec3(0.0);
}
