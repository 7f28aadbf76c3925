/* json.h: a small streaming JSON writer for `--json` output: exactly one
 * object on stdout, strings escaped, non-finite numbers written as null. */
#ifndef RADM_JSON_H
#define RADM_JSON_H

#include <stdint.h>
#include <stdio.h>

typedef struct radm_json {
    FILE *out;
    int depth;
    int need_comma[32];
    int after_key;
} radm_json;

void radm_json_begin(radm_json *j, FILE *out);     /* opens the top-level object */
void radm_json_end(radm_json *j);                  /* closes it and writes a newline */
void radm_json_key(radm_json *j, const char *key); /* the next value belongs to key */
void radm_json_object(radm_json *j);               /* { */
void radm_json_object_end(radm_json *j);           /* } */
void radm_json_array(radm_json *j);                /* [ */
void radm_json_array_end(radm_json *j);            /* ] */
void radm_json_string(radm_json *j, const char *s);
void radm_json_number(radm_json *j, double v); /* %.9g; NaN/Inf -> null */
void radm_json_uint(radm_json *j, uint64_t v);
void radm_json_int(radm_json *j, int64_t v);
void radm_json_bool(radm_json *j, int v);
void radm_json_null(radm_json *j);

/* key + value shorthands */
void radm_json_kstring(radm_json *j, const char *key, const char *s);
void radm_json_knumber(radm_json *j, const char *key, double v);
void radm_json_kuint(radm_json *j, const char *key, uint64_t v);
void radm_json_kint(radm_json *j, const char *key, int64_t v);
void radm_json_kbool(radm_json *j, const char *key, int v);
void radm_json_kvec3(radm_json *j, const char *key, const float v[3]);

#endif
