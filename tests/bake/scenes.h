/* scenes.h: in-memory test scenes for the bake tests (no files, no importer):
 * quads, boxes, the Cornell box at any scale, the sealed two-room scene. */
#ifndef RADM_TEST_SCENES_H
#define RADM_TEST_SCENES_H

#include "radm_scene.h"

radm_scene *ts_new(void);
void ts_free(radm_scene *s);
uint32_t ts_material(radm_scene *s, float r, float g, float b, float er, float eg, float eb, int double_sided);
/* A planar quad p0 p1 p2 p3 (in order around it) whose front faces the
 * point `toward` (its winding is chosen so). */
void ts_quad(radm_scene *s, const double p0[3], const double p1[3], const double p2[3], const double p3[3],
             uint32_t mat, const double toward[3]);
/* The same quad cut into sub x sub quads (small triangles). */
void ts_quad_split(radm_scene *s, const double p0[3], const double p1[3], const double p2[3], const double p3[3],
                   uint32_t mat, const double toward[3], int sub);
/* A 1 cd white point light at (x, y, z) in *storage, the scene's only
 * light (the space it reaches is where the patches' surfaces are looked
 * for); the caller sets s->lights = NULL before ts_free. */
void ts_point_light(radm_scene *s, radm_light *storage, double x, double y, double z);
/* An axis-aligned box with its faces facing inward (a room) or outward. */
void ts_box(radm_scene *s, const double mn[3], const double mx[3], uint32_t mat, int inward);
/* The Cornell box (the measured data of examples/cornell/README.md, millimetres times mm_to_m metres):
 * open front, white floor/ceiling/back, red and green walls, two blocks and
 * the light quad just below the ceiling. */
radm_scene *ts_cornell(double mm_to_m);
/* Two sealed rooms side by side sharing a wall of thickness `wall` (metres):
 * the left one has a light, the right one none. Rooms 1 m cubes. */
radm_scene *ts_two_rooms(double wall);

#endif
