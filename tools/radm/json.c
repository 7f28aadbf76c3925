#include "json.h"

#include <assert.h>
#include <inttypes.h>
#include <math.h>

static void sep(radm_json *j)
{
    if (j->after_key) {
        j->after_key = 0;
        return;
    }
    if (j->need_comma[j->depth]) fputc(',', j->out);
    j->need_comma[j->depth] = 1;
}

static void open_(radm_json *j, char c)
{
    sep(j);
    fputc(c, j->out);
    assert(j->depth + 1 < (int)(sizeof j->need_comma / sizeof j->need_comma[0]));
    j->need_comma[++j->depth] = 0;
}

static void close_(radm_json *j, char c)
{
    assert(j->depth > 0);
    j->depth--;
    fputc(c, j->out);
}

void radm_json_begin(radm_json *j, FILE *out)
{
    j->out = out;
    j->depth = 0;
    j->need_comma[0] = 0;
    j->after_key = 0;
    open_(j, '{');
}

void radm_json_end(radm_json *j)
{
    close_(j, '}');
    fputc('\n', j->out);
    fflush(j->out);
}

static void write_string(FILE *out, const char *s)
{
    fputc('"', out);
    for (const unsigned char *p = (const unsigned char *)(s ? s : ""); *p; p++) {
        switch (*p) {
        case '"': fputs("\\\"", out); break;
        case '\\': fputs("\\\\", out); break;
        case '\n': fputs("\\n", out); break;
        case '\r': fputs("\\r", out); break;
        case '\t': fputs("\\t", out); break;
        default:
            if (*p < 0x20)
                fprintf(out, "\\u%04x", *p);
            else
                fputc(*p, out);
        }
    }
    fputc('"', out);
}

void radm_json_key(radm_json *j, const char *key)
{
    sep(j);
    write_string(j->out, key);
    fputc(':', j->out);
    j->after_key = 1;
}

void radm_json_object(radm_json *j) { open_(j, '{'); }
void radm_json_object_end(radm_json *j) { close_(j, '}'); }
void radm_json_array(radm_json *j) { open_(j, '['); }
void radm_json_array_end(radm_json *j) { close_(j, ']'); }

void radm_json_string(radm_json *j, const char *s)
{
    sep(j);
    write_string(j->out, s);
}

void radm_json_number(radm_json *j, double v)
{
    sep(j);
    if (isfinite(v))
        fprintf(j->out, "%.9g", v);
    else
        fputs("null", j->out);
}

void radm_json_uint(radm_json *j, uint64_t v)
{
    sep(j);
    fprintf(j->out, "%" PRIu64, v);
}

void radm_json_int(radm_json *j, int64_t v)
{
    sep(j);
    fprintf(j->out, "%" PRId64, v);
}

void radm_json_bool(radm_json *j, int v)
{
    sep(j);
    fputs(v ? "true" : "false", j->out);
}

void radm_json_null(radm_json *j)
{
    sep(j);
    fputs("null", j->out);
}

void radm_json_kstring(radm_json *j, const char *key, const char *s)
{
    radm_json_key(j, key);
    radm_json_string(j, s);
}
void radm_json_knumber(radm_json *j, const char *key, double v)
{
    radm_json_key(j, key);
    radm_json_number(j, v);
}
void radm_json_kuint(radm_json *j, const char *key, uint64_t v)
{
    radm_json_key(j, key);
    radm_json_uint(j, v);
}
void radm_json_kint(radm_json *j, const char *key, int64_t v)
{
    radm_json_key(j, key);
    radm_json_int(j, v);
}
void radm_json_kbool(radm_json *j, const char *key, int v)
{
    radm_json_key(j, key);
    radm_json_bool(j, v);
}

void radm_json_kvec3(radm_json *j, const char *key, const float v[3])
{
    radm_json_key(j, key);
    radm_json_array(j);
    for (int i = 0; i < 3; i++) radm_json_number(j, v[i]);
    radm_json_array_end(j);
}
