/* gltf_cli.h: the glTF halves of `radm info` and `radm validate`, so that
 * cmd_info.c / cmd_validate.c (the .radm halves) need not know the importer.
 * Implemented in gltf_cli.c on top of formats/gltf. */
#ifndef RADM_GLTF_CLI_H
#define RADM_GLTF_CLI_H

/* One problem found by a validator: the file, the place in it (a JSON
 * pointer such as "/extensions/RADM_radiosity_transfer/uri", or a .radm
 * section and byte), and a one-line message. */
typedef void (*radm_problem_fn)(void *user, const char *file, const char *where, const char *message);

/* `radm info FILE.gltf|glb`: what the importer sees (triangles, materials,
 * lights, bounds, and the .radm it references when baked). With json, exactly
 * one JSON object on stdout. Returns the exit status (0, or 1 when the file is
 * rejected, after one line on stderr). */
int radm_info_gltf(const char *path, int json);

/* Validates a .gltf/.glb and, when it carries RADM_radiosity_transfer, the
 * extension and the .radm it references. Every problem goes to report.
 * Returns the number of problems (0 = valid). */
int radm_validate_gltf(const char *path, radm_problem_fn report, void *user);

#endif
