/* test_runtime_gl.c: the GL runtime under Mesa llvmpipe (headless EGL):
 * the same radiosity as the CPU runtime, the tiles kept compressed at the
 * file's byte size, refusals before any GL call or upload, and the Mesa BC1
 * rule of radm/bc1.h against llvmpipe's own texel values. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <epoxy/gl.h>

#include "check.h"
#include "counting_alloc.h"
#include "gl_context.h"
#include "radm/bc1.h"
#include "radm/container.h"
#include "radm/runtime.h"
#include "radm/runtime_gl.h"
#include "radm_synth.h"
#include "synth_load.h"

static radm_gl_context *ctx;

static int have_context(void)
{
    if (ctx) return 1;
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_result r = radm_gl_context_create(&ctx, &err);
    CHECK_MSG(r == RADM_OK, "no headless GL context: %s", err.message);
    return r == RADM_OK;
}


/* ---- GL against CPU ------------------------------------------------------------ */

static double compare(const float *a, const float *b, size_t count)
{
    double scale = 0.0, worst = 0.0;
    for (size_t i = 0; i < count; i++) scale = fmax(scale, fabs(a[i]));
    for (size_t i = 0; i < count; i++) {
        double m = fmax(fmax(fabs(a[i]), fabs(b[i])), 1e-6 * scale);
        double e = m > 0 ? fabs(a[i] - b[i]) / m : 0.0;
        if (!(e <= worst)) worst = isnan(e) ? INFINITY : e;
    }
    return worst;
}

typedef struct case_info {
    uint32_t n, m, channels, tile_size, decoder;
    uint64_t seed;
} case_info;

static void check_asset(const radm_asset *asset, const case_info *o);

static void check_gl_vs_cpu(const radm_synth_options *so)
{
    loaded l;
    if (!have_context() || !load_synth(so, &l)) return;
    case_info o = {so->n, so->m, so->channels, so->tile_size, so->decoder, so->seed};
    check_asset(&l.asset, &o);
    free(l.bytes);
}

static void check_asset(const radm_asset *asset, const case_info *o)
{
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_runtime *rt = NULL;
    radm_gl *gl = NULL;
    CHECK_EQ_INT(radm_runtime_create(asset, &(radm_runtime_options){.threads = 2}, &rt, &err), RADM_OK);
    radm_result r = radm_gl_create(asset, radm_gl_context_get_proc, NULL, &gl, &err);
    CHECK_MSG(r == RADM_OK, "radm_gl_create: %s (%s)", err.message, err.where);
    if (gl && radm_gl_driver_rule(gl) == RADM_BC1_DECODER_MESA) /* llvmpipe */
        CHECK_EQ_INT(radm_gl_decodes_in_shader(gl), o->decoder != RADM_BC1_DECODER_MESA);
    if (rt && gl) {
        const size_t count = (size_t)o->n * 3;
        float *direct = malloc(count * 4), *cpu = malloc(count * 4), *gpu = malloc(count * 4);
        uint64_t rng = o->seed + 100;
        for (int frame = 0; frame < 2; frame++) {
            for (size_t i = 0; i < count; i++) direct[i] = (float)(5.0 * radm_synth_uniform(&rng));
            CHECK_EQ_INT(radm_runtime_solve(rt, direct, cpu, &err), RADM_OK);
            uint32_t tex = 0;
            CHECK_EQ_INT(radm_gl_set_direct(gl, direct, &err), RADM_OK);
            CHECK_EQ_INT(radm_gl_solve(gl, 0, &tex, &err), RADM_OK);
            CHECK(tex == radm_gl_output_texture(gl) && tex != 0);
            memset(gpu, 0, count * 4);
            CHECK_EQ_INT(radm_gl_read_radiosity(gl, gpu, &err), RADM_OK);
            double worst = compare(cpu, gpu, count);
            CHECK_MSG(worst <= 1e-3, "n %u m %u ch %u ts %u rule %u: GL vs CPU relative difference %.3g", o->n, o->m,
                      o->channels, o->tile_size, o->decoder, worst);
            double num = 0.0, den = 0.0;
            for (size_t i = 0; i < count; i++) {
                num += ((double)cpu[i] - gpu[i]) * ((double)cpu[i] - gpu[i]);
                den += (double)cpu[i] * cpu[i];
            }
            CHECK_MSG(den == 0.0 || sqrt(num / den) <= 1e-4, "rule %u: GL vs CPU relative RMS %.3g", o->decoder,
                      sqrt(num / (den > 0 ? den : 1)));
        }
        /* The engine's own buffer instead of the runtime's. */
        GLuint buf = 0;
        glGenBuffers(1, &buf);
        glBindBuffer(GL_ARRAY_BUFFER, buf);
        glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(count * 4), direct, GL_STATIC_DRAW);
        glBindBuffer(GL_ARRAY_BUFFER, 0);
        CHECK_EQ_INT(radm_gl_solve(gl, buf, NULL, &err), RADM_OK);
        CHECK_EQ_INT(radm_gl_read_radiosity(gl, gpu, &err), RADM_OK);
        CHECK_LE(compare(cpu, gpu, count), 1e-3);
        /* A buffer too small is refused. */
        GLuint small = 0;
        glGenBuffers(1, &small);
        glBindBuffer(GL_ARRAY_BUFFER, small);
        glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(count * 4 - 4), direct, GL_STATIC_DRAW);
        glBindBuffer(GL_ARRAY_BUFFER, 0);
        memset(&err, 0, sizeof err);
        CHECK_EQ_INT(radm_gl_solve(gl, small, NULL, &err), RADM_ERROR_GL);
        /* A non-finite direct light is refused before the upload, naming
         * the patch; the last good frame stays. */
        if (o->n > 2) {
            direct[2 * 3 + 2] = NAN;
            memset(&err, 0, sizeof err);
            CHECK_EQ_INT(radm_gl_set_direct(gl, direct, &err), RADM_ERROR_INVALID_ARGUMENT);
            CHECK_MSG(strstr(err.message, "patch 2 channel B is NaN") != NULL, "said: %s", err.message);
            memset(&err, 0, sizeof err);
            CHECK_EQ_INT(radm_gl_solve(gl, 0, NULL, &err), RADM_OK);
            CHECK_EQ_INT(radm_gl_read_radiosity(gl, gpu, &err), RADM_OK);
            int finite = 1;
            for (size_t i = 0; i < count; i++) finite &= isfinite(gpu[i]) != 0;
            CHECK(finite);
        }
        glDeleteBuffers(1, &buf);
        glDeleteBuffers(1, &small);
        free(direct);
        free(cpu);
        free(gpu);
    }
    radm_gl_destroy(gl);
    radm_runtime_destroy(rt);
}

/* Baked files too: RADM_RUNTIME_TEST_FILES="a.radm:b.radm" (the integrator
 * points it at the baked Cornell box). */
static void test_gl_matches_cpu_on_files(void)
{
    const char *list = getenv("RADM_RUNTIME_TEST_FILES");
    if (!REQUIRE(list && *list, "RADM_RUNTIME_TEST_FILES (baked .radm files)",
                 "run through ctest, which sets it to the baked Cornell fixture") ||
        !have_context())
        return;
    char buf[4096];
    snprintf(buf, sizeof buf, "%s", list);
    for (char *path = strtok(buf, ":"); path; path = strtok(NULL, ":")) {
        radm_file_bytes bytes;
        radm_asset asset;
        radm_error err;
        memset(&bytes, 0, sizeof bytes);
        memset(&err, 0, sizeof err);
        radm_result r = radm_file_map(path, &bytes, &err);
        if (r == RADM_OK) r = radm_parse(bytes.data, bytes.size, &asset, &err);
        CHECK_MSG(r == RADM_OK, "%s: %s", path, err.message);
        if (r == RADM_OK) {
            case_info o = {asset.meta.patch_count, asset.meta.matrix_size, asset.meta.channel_count,
                           asset.meta.tile_size,   asset.meta.bc1_decoder, 7};
            fprintf(stderr, "checking %s (N %u, M %u, BC1 rule %u)\n", path, o.n, o.m, asset.meta.bc1_decoder);
            check_asset(&asset, &o);
        }
        radm_file_release(&bytes);
    }
}

static void test_gl_matches_cpu(void)
{
    /* Sparse part, emitters, patches outside the matrix, M not a multiple of 4. */
    radm_synth_options a = {.n = 300,
                            .m = 261,
                            .channels = 3,
                            .tile_size = 32,
                            .decoder = 4,
                            .feed = RADM_FEED_DIRECT,
                            .absent = 0.3,
                            .sparse = 1,
                            .emitters = 3,
                            .seed = 1};
    /* Grey, 25 tiles per row: two draws per tile row summed by blending. */
    radm_synth_options b = {.n = 120,
                            .m = 100,
                            .channels = 1,
                            .tile_size = 4,
                            .decoder = 4,
                            .feed = RADM_FEED_DIRECT,
                            .absent = 0.2,
                            .sparse = 1,
                            .seed = 2};
    /* Feed emission, no sparse part, one tile. */
    radm_synth_options c = {.n = 64,
                            .m = 64,
                            .channels = 3,
                            .tile_size = 64,
                            .decoder = 4,
                            .feed = RADM_FEED_EMISSION,
                            .absent = 0.0,
                            .sparse = 0,
                            .seed = 3};
    /* More patches than one output row (1024), most outside the matrix. */
    radm_synth_options d = {.n = 1100,
                            .m = 300,
                            .channels = 3,
                            .tile_size = 128,
                            .decoder = 4,
                            .feed = RADM_FEED_DIRECT,
                            .absent = 0.25,
                            .sparse = 1,
                            .seed = 4};
    /* No matrix at all (every patch outside it): B = E + D. */
    radm_synth_options e = {
        .n = 10, .m = 0, .channels = 3, .tile_size = 16, .decoder = 4, .feed = RADM_FEED_DIRECT, .seed = 5};
    /* One patch. */
    radm_synth_options f = {
        .n = 1, .m = 1, .channels = 1, .tile_size = 4, .decoder = 4, .feed = RADM_FEED_EMISSION, .seed = 6};
    /* Files encoded for the other rules than llvmpipe's (Mesa): the tiles
     * decoded in the shader by the file's rule give the CPU runtime's frame
     * (they differed by up to 44% of the mean on a patch before). */
    for (uint32_t rule = RADM_BC1_DECODER_D3D10; rule <= RADM_BC1_DECODER_MESA; rule++) {
        radm_synth_options r = a;
        r.decoder = rule;
        r.seed = 40 + rule;
        check_gl_vs_cpu(&r);
        radm_synth_options g = b;
        g.decoder = rule;
        g.seed = 50 + rule;
        check_gl_vs_cpu(&g);
    }
    check_gl_vs_cpu(&e);
    check_gl_vs_cpu(&f);
    check_gl_vs_cpu(&a);
    check_gl_vs_cpu(&b);
    check_gl_vs_cpu(&c);
    check_gl_vs_cpu(&d);
}

/* ---- the textures stay compressed ---------------------------------------------------- */

static void test_gl_textures_compressed(void)
{
    radm_synth_options o = {.n = 200,
                            .m = 200,
                            .channels = 3,
                            .tile_size = 64,
                            .decoder = 4,
                            .feed = RADM_FEED_DIRECT,
                            .absent = 0.3,
                            .sparse = 1,
                            .seed = 11};
    loaded l;
    if (!have_context() || !load_synth(&o, &l)) return;
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_gl *gl = NULL;
    CHECK_EQ_INT(radm_gl_create(&l.asset, radm_gl_context_get_proc, NULL, &gl, &err), RADM_OK);
    if (gl) {
        size_t file_bytes = 0;
        int present = 0, absent = 0;
        for (uint32_t ty = 0; ty < l.asset.tiles_y; ty++)
            for (uint32_t tx = 0; tx < l.asset.tiles_x; tx++) {
                size_t bytes = 0;
                const uint8_t *blocks = radm_tile_blocks(&l.asset, tx, ty, &bytes);
                GLuint tex = radm_gl_tile_texture(gl, tx, ty);
                if (!blocks) {
                    CHECK(tex == 0);
                    absent++;
                    continue;
                }
                present++;
                file_bytes += bytes;
                GLint compressed = 0, size = 0, format = 0;
                glBindTexture(GL_TEXTURE_2D, tex);
                glGetTexLevelParameteriv(GL_TEXTURE_2D, 0, GL_TEXTURE_COMPRESSED, &compressed);
                glGetTexLevelParameteriv(GL_TEXTURE_2D, 0, GL_TEXTURE_COMPRESSED_IMAGE_SIZE, &size);
                glGetTexLevelParameteriv(GL_TEXTURE_2D, 0, GL_TEXTURE_INTERNAL_FORMAT, &format);
                CHECK_EQ_INT(compressed, GL_TRUE);
                CHECK_EQ_INT(size, (long long)bytes);
                CHECK_EQ_INT(format, GL_COMPRESSED_RGB_S3TC_DXT1_EXT);
            }
        glBindTexture(GL_TEXTURE_2D, 0);
        CHECK(present > 0 && absent > 0);
        CHECK_EQ_INT(radm_gl_dense_bytes(gl), (long long)file_bytes);
        CHECK(radm_gl_memory_bytes(gl) > file_bytes);
        CHECK_EQ_INT(glGetError(), GL_NO_ERROR);
    }
    radm_gl_destroy(gl);
    free(l.bytes);
}

/* ---- refusals ---------------------------------------------------------------------- */

static int proc_calls;
static int upload_calls;
static int hide_s3tc;
static GLint fake_max_texture;
static PFNGLGETSTRINGIPROC real_get_stringi;
static PFNGLGETINTEGERVPROC real_get_integerv;
static PFNGLCOMPRESSEDTEXIMAGE2DPROC real_compressed;
static const char *missing_function;

static void *counting_proc(void *user, const char *name)
{
    (void)user;
    proc_calls++;
    return radm_gl_context_get_proc(NULL, name);
}

static const GLubyte *APIENTRY wrap_get_stringi(GLenum name, GLuint index)
{
    const GLubyte *s = real_get_stringi(name, index);
    if (hide_s3tc && name == GL_EXTENSIONS && s && (strstr((const char *)s, "s3tc") || strstr((const char *)s, "dxt1")))
        return (const GLubyte *)"GL_RADM_hidden";
    return s;
}

static void APIENTRY wrap_get_integerv(GLenum pname, GLint *data)
{
    if (hide_s3tc && pname == GL_NUM_COMPRESSED_TEXTURE_FORMATS) {
        *data = 0;
        return;
    }
    real_get_integerv(pname, data);
    if (fake_max_texture && pname == GL_MAX_TEXTURE_SIZE) *data = fake_max_texture;
}

static void APIENTRY wrap_compressed(GLenum target, GLint level, GLenum format, GLsizei w, GLsizei h, GLint border,
                                     GLsizei size, const void *data)
{
    upload_calls++;
    real_compressed(target, level, format, w, h, border, size, data);
}

/* A context as an engine without S3TC (or with small limits) would show it. */
static void *wrapping_proc(void *user, const char *name)
{
    (void)user;
    union {
        void *ptr;
        PFNGLGETSTRINGIPROC s;
        PFNGLGETINTEGERVPROC i;
        PFNGLCOMPRESSEDTEXIMAGE2DPROC c;
    } u;
    if (missing_function && strcmp(name, missing_function) == 0) return NULL;
    u.ptr = radm_gl_context_get_proc(NULL, name);
    if (strcmp(name, "glGetStringi") == 0) {
        real_get_stringi = u.s;
        u.s = wrap_get_stringi;
    } else if (strcmp(name, "glGetIntegerv") == 0) {
        real_get_integerv = u.i;
        u.i = wrap_get_integerv;
    } else if (strcmp(name, "glCompressedTexImage2D") == 0) {
        real_compressed = u.c;
        u.c = wrap_compressed;
    }
    return u.ptr;
}

static void test_gl_damaged_refused_before_gl(void)
{
    radm_synth_options o = {.n = 100,
                            .m = 90,
                            .channels = 3,
                            .tile_size = 32,
                            .decoder = 4,
                            .feed = RADM_FEED_DIRECT,
                            .absent = 0.0,
                            .sparse = 1,
                            .seed = 21};
    loaded l;
    if (!have_context() || !load_synth(&o, &l)) return;
    radm_error err;
    radm_asset asset;
    radm_gl *gl = NULL;
    uint8_t *bad = malloc(l.size);
    /* One flipped bit in the dense blocks (its checksum), a truncated file,
     * a wrong magic. */
    const radm_section_info *dens = radm_find_section(&l.asset, RADM_SECTION_DENS);
    CHECK(dens != NULL);
    size_t flip = dens ? (size_t)dens->offset + 17 : l.size / 2;
    const size_t cut[3] = {l.size, l.size - 64, l.size};
    for (int k = 0; k < 3; k++) {
        memcpy(bad, l.bytes, l.size);
        if (k == 0) bad[flip] ^= 0x10;
        if (k == 2) bad[1] = 'X';
        memset(&err, 0, sizeof err);
        proc_calls = 0;
        radm_result r = radm_gl_load_memory(bad, cut[k], &asset, counting_proc, NULL, &gl, &err);
        CHECK(r != RADM_OK);
        CHECK(gl == NULL);
        CHECK_EQ_INT(proc_calls, 0);
        CHECK(err.message[0] != '\0');
    }
    /* The intact file through the same door works. */
    memset(&err, 0, sizeof err);
    proc_calls = 0;
    CHECK_EQ_INT(radm_gl_load_memory(l.bytes, l.size, &asset, counting_proc, NULL, &gl, &err), RADM_OK);
    CHECK(proc_calls > 0);
    radm_gl_destroy(gl);
    free(bad);
    free(l.bytes);
}

static void test_gl_missing_s3tc(void)
{
    radm_synth_options o = {.n = 100,
                            .m = 100,
                            .channels = 3,
                            .tile_size = 32,
                            .decoder = 4,
                            .feed = RADM_FEED_DIRECT,
                            .absent = 0.0,
                            .sparse = 0,
                            .seed = 31};
    loaded l;
    if (!have_context() || !load_synth(&o, &l)) return;
    radm_error err;
    radm_gl *gl = NULL;

    hide_s3tc = 1;
    upload_calls = 0;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_gl_create(&l.asset, wrapping_proc, NULL, &gl, &err), RADM_ERROR_GL);
    CHECK(gl == NULL);
    CHECK_MSG(strstr(err.message, "BC1") && strstr(err.message, "GL_EXT_texture_compression_s3tc"), "message: %s",
              err.message);
    CHECK_EQ_INT(upload_calls, 0);
    hide_s3tc = 0;

    fake_max_texture = 16;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_gl_create(&l.asset, wrapping_proc, NULL, &gl, &err), RADM_ERROR_GL);
    CHECK_MSG(strstr(err.message, "GL_MAX_TEXTURE_SIZE") != NULL, "message: %s", err.message);
    CHECK_EQ_INT(upload_calls, 0);
    fake_max_texture = 0;

    missing_function = "glTexBuffer";
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_gl_create(&l.asset, wrapping_proc, NULL, &gl, &err), RADM_ERROR_GL);
    CHECK_MSG(strstr(err.message, "glTexBuffer") != NULL, "message: %s", err.message);
    missing_function = NULL;

    /* Unhidden, the same wrapper uploads every tile. */
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_gl_create(&l.asset, wrapping_proc, NULL, &gl, &err), RADM_OK);
    /* every tile, and the 64-block probe of the driver's BC1 rule */
    CHECK_EQ_INT(upload_calls, (long long)l.asset.tiles_x * l.asset.tiles_y + 1);
    radm_gl_destroy(gl);
    free(l.bytes);
}

/* ---- the Mesa rule against llvmpipe ------------------------------------------------- */

static const char *const fetch_vs =
    "#version 330 core\n"
    "void main() {\n"
    "    vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);\n"
    "    gl_Position = vec4(p, 0.0, 1.0);\n"
    "}\n";
static const char *const fetch_fs =
    "#version 330 core\n"
    "uniform sampler2D t;\n"
    "layout(location = 0) out vec4 o;\n"
    "void main() { o = vec4(texelFetch(t, ivec2(gl_FragCoord.xy), 0).rgb * 255.0, 1.0); }\n";

static GLuint fetch_program(void)
{
    GLuint vs = glCreateShader(GL_VERTEX_SHADER), fs = glCreateShader(GL_FRAGMENT_SHADER);
    glShaderSource(vs, 1, &fetch_vs, NULL);
    glShaderSource(fs, 1, &fetch_fs, NULL);
    glCompileShader(vs);
    glCompileShader(fs);
    GLuint p = glCreateProgram();
    glAttachShader(p, vs);
    glAttachShader(p, fs);
    glLinkProgram(p);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    CHECK(ok);
    return p;
}

static void test_gl_mesa_rule_matches_llvmpipe(void)
{
    if (!have_context()) return;
    enum { W = 128, BLOCKS = (W / 4) * (W / 4) };
    uint8_t *blocks = malloc(BLOCKS * 8);
    float *texels = malloc((size_t)W * W * 16);
    GLuint prog = fetch_program(), tex = 0, target = 0, fbo = 0, vao = 0;
    glGenVertexArrays(1, &vao);
    glGenTextures(1, &tex);
    glGenTextures(1, &target);
    glBindTexture(GL_TEXTURE_2D, target);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, W, W, 0, GL_RGBA, GL_FLOAT, NULL);
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, target, 0);
    CHECK_EQ_INT(glCheckFramebufferStatus(GL_FRAMEBUFFER), GL_FRAMEBUFFER_COMPLETE);
    uint64_t rng = 12345;
    long long mismatch[5] = {0}, texels_seen = 0;
    for (int batch = 0; batch < 8; batch++) {
        for (int b = 0; b < BLOCKS; b++) {
            uint64_t r = radm_synth_next(&rng);
            memcpy(blocks + b * 8, &r, 8);
            /* Corner cases: equal endpoints, 3-colour mode, extremes. */
            if (b % 16 == 1) memcpy(blocks + b * 8 + 2, blocks + b * 8, 2);
            if (b % 16 == 2) {
                blocks[b * 8 + 0] = 0;
                blocks[b * 8 + 1] = 0;
                blocks[b * 8 + 2] = 0xFF;
                blocks[b * 8 + 3] = 0xFF;
            }
            if (b % 16 == 3) {
                blocks[b * 8 + 0] = 0xFF;
                blocks[b * 8 + 1] = 0xFF;
                blocks[b * 8 + 2] = 0;
                blocks[b * 8 + 3] = 0;
            }
        }
        glBindTexture(GL_TEXTURE_2D, tex);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
        glCompressedTexImage2D(GL_TEXTURE_2D, 0, GL_COMPRESSED_RGB_S3TC_DXT1_EXT, W, W, 0, BLOCKS * 8, blocks);
        glBindFramebuffer(GL_FRAMEBUFFER, fbo);
        glViewport(0, 0, W, W);
        glUseProgram(prog);
        glUniform1i(glGetUniformLocation(prog, "t"), 0);
        glActiveTexture(GL_TEXTURE0);
        glBindVertexArray(vao);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        glReadPixels(0, 0, W, W, GL_RGBA, GL_FLOAT, texels);
        for (int b = 0; b < BLOCKS; b++) {
            const int bx = b % (W / 4), by = b / (W / 4);
            for (int rule = 1; rule <= 4; rule++) {
                uint8_t rgb[16][3];
                radm_bc1_decode_block(blocks + b * 8, (radm_bc1_decoder)rule, rgb);
                for (int t = 0; t < 16; t++) {
                    const float *v = texels + (((size_t)(by * 4 + t / 4) * W) + (size_t)(bx * 4 + t % 4)) * 4;
                    for (int c = 0; c < 3; c++) {
                        long code = lrintf(v[c]);
                        if (code != rgb[t][c]) {
                            if (rule == RADM_BC1_DECODER_MESA && mismatch[rule] < 5)
                                CHECK_FAIL_(
                                    "block %02x%02x%02x%02x %02x%02x%02x%02x texel %d ch %d: llvmpipe %ld, mesa rule %d",
                                    blocks[b * 8], blocks[b * 8 + 1], blocks[b * 8 + 2], blocks[b * 8 + 3],
                                    blocks[b * 8 + 4], blocks[b * 8 + 5], blocks[b * 8 + 6], blocks[b * 8 + 7], t, c,
                                    code, rgb[t][c]);
                            mismatch[rule]++;
                        }
                    }
                }
            }
        }
        texels_seen += (long long)W * W;
    }
    fprintf(stderr, "llvmpipe BC1 texels: %lld; differing channels: d3d10 %lld, nvidia %lld, amd %lld, mesa %lld\n",
            texels_seen, mismatch[1], mismatch[2], mismatch[3], mismatch[4]);
    CHECK_EQ_INT(mismatch[RADM_BC1_DECODER_MESA], 0);
    /* The comparison can tell rules apart: the D3D10 rounding is not Mesa's. */
    CHECK(mismatch[RADM_BC1_DECODER_D3D10] > 0);
    CHECK_EQ_INT(glGetError(), GL_NO_ERROR);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glDeleteFramebuffers(1, &fbo);
    glDeleteTextures(1, &tex);
    glDeleteTextures(1, &target);
    glDeleteVertexArrays(1, &vao);
    glUseProgram(0); /* a deleted program left current would vanish under the runtime's next save/restore */
    glDeleteProgram(prog);
    free(blocks);
    free(texels);
}

/* The runtime's own probe finds llvmpipe's rule (Mesa's), tells it from the
 * others, and says whether it is the file's. */
static void test_gl_rule_probe(void)
{
    if (!have_context()) return;
    for (uint32_t rule = RADM_BC1_DECODER_D3D10; rule < RADM_BC1_DECODER_MAX_ENUM; rule++) {
        radm_synth_options so = {.n = 40,
                                 .m = 36,
                                 .channels = 3,
                                 .tile_size = 16,
                                 .decoder = rule,
                                 .feed = RADM_FEED_DIRECT,
                                 .sparse = 1,
                                 .seed = 50 + rule};
        loaded l;
        if (!load_synth(&so, &l)) return;
        radm_gl *gl = NULL;
        radm_error err;
        memset(&err, 0, sizeof err);
        CHECK_EQ_INT(glGetError(), GL_NO_ERROR);
        CHECK_EQ_INT(radm_gl_create(&l.asset, radm_gl_context_get_proc, NULL, &gl, &err), RADM_OK);
        CHECK_EQ_INT(glGetError(), GL_NO_ERROR);
        if (gl) {
            uint32_t mm[RADM_BC1_DECODER_MAX_ENUM];
            const uint32_t values = radm_gl_rule_probe(gl, mm);
            CHECK_EQ_INT(values, 64 * 16 * 3);
            CHECK_EQ_INT(radm_gl_driver_rule(gl), RADM_BC1_DECODER_MESA);
            CHECK_EQ_INT(radm_gl_rule_matches(gl), rule == RADM_BC1_DECODER_MESA);
            CHECK_EQ_INT(mm[RADM_BC1_DECODER_MESA], 0);
            for (int r = RADM_BC1_DECODER_D3D10; r < RADM_BC1_DECODER_MESA; r++)
                CHECK_MSG(mm[r] > 0, "the probe cannot tell rule %d from Mesa's", r);
            if (rule == RADM_BC1_DECODER_D3D10)
                fprintf(stderr, "probe on llvmpipe: %u values; differing: d3d10 %u, nvidia %u, amd %u, mesa %u\n",
                        values, mm[1], mm[2], mm[3], mm[4]);
            CHECK_EQ_INT(glGetError(), GL_NO_ERROR);
        }
        radm_gl_destroy(gl);
        free(l.bytes);
    }
}

/* radm_indirect() in a shader (the installed include, as an engine uses it)
 * against radm_volume_sample on the CPU runtime's irradiance of the same
 * frame, at points all over the grid with random normals. */
static const char probe_vs[] =
    "#version 330 core\n"
    "void main() {\n"
    "    vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);\n"
    "    gl_Position = vec4(p, 0.0, 1.0);\n"
    "}\n";
static const char probe_fs_main[] =
    "uniform sampler2D q_pos;\n"
    "uniform sampler2D q_nrm;\n"
    "layout(location = 0) out vec4 o;\n"
    "void main() {\n"
    "    ivec2 f = ivec2(gl_FragCoord.xy);\n"
    "    o = vec4(radm_indirect(texelFetch(q_pos, f, 0).xyz, texelFetch(q_nrm, f, 0).xyz), 1.0);\n"
    "}\n";

static GLuint float_tex(int w, int h, const float *data)
{
    GLuint t = 0;
    glGenTextures(1, &t);
    glBindTexture(GL_TEXTURE_2D, t);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, w, h, 0, GL_RGBA, GL_FLOAT, data);
    return t;
}

static void test_gl_volume_matches_cpu(void)
{
    if (!have_context()) return;
    radm_synth_options so = {.n = 400,
                             .m = 380,
                             .channels = 3,
                             .tile_size = 32,
                             .decoder = RADM_BC1_DECODER_MESA,
                             .feed = RADM_FEED_DIRECT,
                             .sparse = 1,
                             .seed = 71};
    loaded l;
    if (!load_synth(&so, &l)) return;
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_gl *gl = NULL;
    radm_runtime *rt = NULL;
    radm_volume *vol = NULL;
    CHECK_EQ_INT(radm_gl_create(&l.asset, radm_gl_context_get_proc, NULL, &gl, &err), RADM_OK);
    CHECK_EQ_INT(radm_runtime_create(&l.asset, NULL, &rt, &err), RADM_OK);
    CHECK_EQ_INT(radm_volume_create(&l.asset, NULL, &vol, &err), RADM_OK);
    if (!gl || !rt || !vol) goto out;
    CHECK(radm_gl_volume_texture(gl, 0) != 0);
    const uint32_t n = l.asset.meta.patch_count;
    float *direct = malloc(sizeof(float) * 3 * n), *irr = malloc(sizeof(float) * 3 * n);
    uint64_t rng = 3;
    for (size_t i = 0; i < (size_t)n * 3; i++) direct[i] = (float)(2.0 * radm_synth_uniform(&rng));
    CHECK_EQ_INT(radm_runtime_irradiance(rt, direct, irr, &err), RADM_OK);
    CHECK_EQ_INT(radm_volume_update(vol, irr, &err), RADM_OK);
    CHECK_EQ_INT(radm_gl_set_direct(gl, direct, &err), RADM_OK);
    CHECK_EQ_INT(radm_gl_solve(gl, 0, NULL, &err), RADM_OK);
    enum { W = 32, H = 32 };
    float *pos = calloc(W * H * 4, sizeof(float)), *nrm = calloc(W * H * 4, sizeof(float)),
          *got = calloc(W * H * 4, sizeof(float));
    const radm_meta *m = &l.asset.meta;
    for (int i = 0; i < W * H; i++) {
        for (int k = 0; k < 3; k++) {
            pos[i * 4 + k] =
                m->grid_origin[k] + (float)((double)m->grid_dims[k] * m->voxel_size * radm_synth_uniform(&rng));
            nrm[i * 4 + k] = (float)(2.0 * radm_synth_uniform(&rng) - 1.0);
        }
        /* a quarter on patch points with their own normals: where surfaces are */
        if (i % 4 == 0) {
            const radm_patch *pa = &l.asset.patches[(uint32_t)(radm_synth_uniform(&rng) * n) % n];
            static const float axis_n[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
            for (int k = 0; k < 3; k++) {
                pos[i * 4 + k] = pa->point[k];
                nrm[i * 4 + k] = axis_n[pa->axis % 6][k];
            }
        }
    }
    /* the shader: the include's text, then a main that evaluates it */
    const char *fs_parts[3] = {"#version 330 core\n", radm_gl_indirect_glsl(), probe_fs_main};
    GLuint vs = glCreateShader(GL_VERTEX_SHADER), fs = glCreateShader(GL_FRAGMENT_SHADER);
    const char *vs_parts[1] = {probe_vs};
    glShaderSource(vs, 1, vs_parts, NULL);
    glShaderSource(fs, 3, fs_parts, NULL);
    glCompileShader(vs);
    glCompileShader(fs);
    GLint ok = 0;
    glGetShaderiv(fs, GL_COMPILE_STATUS, &ok);
    CHECK_MSG(ok, "radm_indirect.glsl does not compile");
    GLuint prog = glCreateProgram();
    glAttachShader(prog, vs);
    glAttachShader(prog, fs);
    glLinkProgram(prog);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLuint tpos = float_tex(W, H, pos), tnrm = float_tex(W, H, nrm), target = float_tex(W, H, NULL), fbo = 0, vao = 0;
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, target, 0);
    glGenVertexArrays(1, &vao);
    CHECK_EQ_INT(radm_gl_volume_bind(gl, prog, 2, &err), RADM_OK);
    glUseProgram(prog);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, tpos);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, tnrm);
    glUniform1i(glGetUniformLocation(prog, "q_pos"), 0);
    glUniform1i(glGetUniformLocation(prog, "q_nrm"), 1);
    glViewport(0, 0, W, H);
    glBindVertexArray(vao);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glReadPixels(0, 0, W, H, GL_RGBA, GL_FLOAT, got);
    CHECK_EQ_INT(glGetError(), GL_NO_ERROR);
    double mean = 0.0;
    for (size_t i = 0; i < (size_t)n * 3; i++) mean += fabs(irr[i]);
    mean /= (double)n * 3;
    double worst = 0.0;
    int nonzero = 0;
    for (int i = 0; i < W * H; i++) {
        float want[3];
        radm_volume_sample(vol, &pos[i * 4], &nrm[i * 4], want);
        for (int k = 0; k < 3; k++) {
            worst = fmax(worst, fabs((double)got[i * 4 + k] - want[k]) / mean);
            nonzero += want[k] != 0.0f;
        }
    }
    fprintf(stderr, "volume: GL radm_indirect vs radm_volume_sample at %d points: worst %.3g of the mean irradiance\n",
            W * H, worst);
    CHECK(nonzero > W * H / 4);
    CHECK_LE(worst, 2e-2);
    glUseProgram(0);
    {
        /* The tools' helper runs the same include: the same values bit for
         * bit, and across more points than one draw holds (2^18). */
        const size_t big = 300000;
        float *p3 = malloc(big * 3 * sizeof(float)), *n3 = malloc(big * 3 * sizeof(float)),
              *o3 = malloc(big * 3 * sizeof(float));
        for (size_t i = 0; i < big; i++)
            for (int k = 0; k < 3; k++) {
                p3[i * 3 + k] = pos[(i % (W * H)) * 4 + k];
                n3[i * 3 + k] = nrm[(i % (W * H)) * 4 + k];
            }
        CHECK_EQ_INT(radm_gl_volume_sample_points(gl, p3, n3, big, o3, &err), RADM_OK);
        size_t same = 0;
        for (size_t i = 0; i < big; i++) same += memcmp(&o3[i * 3], &got[(i % (W * H)) * 4], 3 * sizeof(float)) == 0;
        CHECK_MSG(same == big, "radm_gl_volume_sample_points differs from the include at %zu of %zu points", big - same,
                  big);
        /* Turned off, a solve leaves the volume as it was; on, it follows. */
        float *bright = malloc(sizeof(float) * 3 * n), *o2 = malloc(sizeof(float) * 3 * W * H);
        for (size_t i = 0; i < (size_t)n * 3; i++) bright[i] = 2.0f * direct[i];
        radm_gl_volume_enable(gl, 0);
        CHECK_EQ_INT(radm_gl_set_direct(gl, bright, &err), RADM_OK);
        CHECK_EQ_INT(radm_gl_solve(gl, 0, NULL, &err), RADM_OK);
        CHECK_EQ_INT(radm_gl_volume_sample_points(gl, p3, n3, (size_t)W * H, o2, &err), RADM_OK);
        CHECK(memcmp(o2, o3, sizeof(float) * 3 * W * H) == 0);
        radm_gl_volume_enable(gl, 1);
        CHECK_EQ_INT(radm_gl_solve(gl, 0, NULL, &err), RADM_OK);
        CHECK_EQ_INT(radm_gl_volume_sample_points(gl, p3, n3, (size_t)W * H, o2, &err), RADM_OK);
        double ratio_num = 0.0, ratio_den = 0.0;
        for (size_t i = 0; i < (size_t)W * H * 3; i++) {
            ratio_num += o2[i];
            ratio_den += o3[i];
        }
        CHECK_MSG(ratio_den > 0.0 && fabs(ratio_num / ratio_den - 2.0) < 1e-2, "twice the light gives %.4f times",
                  ratio_den > 0.0 ? ratio_num / ratio_den : 0.0);
        GLint cur = -1;
        glGetIntegerv(GL_CURRENT_PROGRAM, &cur);
        CHECK_EQ_INT(cur, 0);
        CHECK_EQ_INT(glGetError(), GL_NO_ERROR);
        free(bright);
        free(o2);
        free(p3);
        free(n3);
        free(o3);
    }
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glDeleteFramebuffers(1, &fbo);
    glDeleteVertexArrays(1, &vao);
    glDeleteTextures(1, &tpos);
    glDeleteTextures(1, &tnrm);
    glDeleteTextures(1, &target);
    glDeleteProgram(prog);
    free(pos);
    free(nrm);
    free(got);
    free(direct);
    free(irr);
out:
    radm_volume_destroy(vol);
    radm_runtime_destroy(rt);
    radm_gl_destroy(gl);
    free(l.bytes);
}

/* ---- the engine's GL state ---------------------------------------------------------- */

/* What an engine may have left set when it calls the runtime, and what it
 * expects to find afterwards. */
typedef struct snapshot {
    GLint draw_fbo, read_fbo, program, vao, active, viewport[4], scissor[4], array_buf, pack_buf, unpack_buf,
        texture_buf, polygon[2], blend[6], store[16], stencil_func, depth_func;
    GLboolean mask[4], caps[20];
    GLfloat clear[4];
    GLint tex2d[16], tex3d[16], texbuf[16], sampler[16];
} snapshot;

static const GLenum snap_caps[20] = {GL_BLEND,           GL_DEPTH_TEST,       GL_SCISSOR_TEST,
                                     GL_STENCIL_TEST,    GL_CULL_FACE,        GL_RASTERIZER_DISCARD,
                                     GL_COLOR_LOGIC_OP,  GL_FRAMEBUFFER_SRGB, GL_SAMPLE_ALPHA_TO_COVERAGE,
                                     GL_SAMPLE_COVERAGE, GL_SAMPLE_MASK,      GL_POLYGON_OFFSET_FILL,
                                     GL_CLIP_DISTANCE0,  GL_CLIP_DISTANCE1,   GL_CLIP_DISTANCE2,
                                     GL_CLIP_DISTANCE3,  GL_CLIP_DISTANCE4,   GL_CLIP_DISTANCE5,
                                     GL_CLIP_DISTANCE6,  GL_CLIP_DISTANCE7};
static const GLenum snap_store[16] = {
    GL_UNPACK_ALIGNMENT,    GL_PACK_ALIGNMENT,    GL_UNPACK_ROW_LENGTH,  GL_PACK_ROW_LENGTH,
    GL_UNPACK_SKIP_ROWS,    GL_PACK_SKIP_ROWS,    GL_UNPACK_SKIP_PIXELS, GL_PACK_SKIP_PIXELS,
    GL_UNPACK_IMAGE_HEIGHT, GL_PACK_IMAGE_HEIGHT, GL_UNPACK_SKIP_IMAGES, GL_PACK_SKIP_IMAGES,
    GL_UNPACK_SWAP_BYTES,   GL_PACK_SWAP_BYTES,   GL_UNPACK_LSB_FIRST,   GL_PACK_LSB_FIRST};

static void take_snapshot(snapshot *s)
{
    memset(s, 0, sizeof *s);
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &s->draw_fbo);
    glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &s->read_fbo);
    glGetIntegerv(GL_CURRENT_PROGRAM, &s->program);
    glGetIntegerv(GL_VERTEX_ARRAY_BINDING, &s->vao);
    glGetIntegerv(GL_ACTIVE_TEXTURE, &s->active);
    glGetIntegerv(GL_VIEWPORT, s->viewport);
    glGetIntegerv(GL_SCISSOR_BOX, s->scissor);
    glGetIntegerv(GL_ARRAY_BUFFER_BINDING, &s->array_buf);
    glGetIntegerv(GL_PIXEL_PACK_BUFFER_BINDING, &s->pack_buf);
    glGetIntegerv(GL_PIXEL_UNPACK_BUFFER_BINDING, &s->unpack_buf);
    glGetIntegerv(GL_TEXTURE_BUFFER, &s->texture_buf);
    glGetIntegerv(GL_POLYGON_MODE, s->polygon);
    glGetIntegerv(GL_STENCIL_FUNC, &s->stencil_func);
    glGetIntegerv(GL_DEPTH_FUNC, &s->depth_func);
    static const GLenum bq[6] = {GL_BLEND_SRC_RGB,   GL_BLEND_DST_RGB,      GL_BLEND_SRC_ALPHA,
                                 GL_BLEND_DST_ALPHA, GL_BLEND_EQUATION_RGB, GL_BLEND_EQUATION_ALPHA};
    for (int i = 0; i < 6; i++) glGetIntegerv(bq[i], &s->blend[i]);
    for (int i = 0; i < 16; i++) glGetIntegerv(snap_store[i], &s->store[i]);
    glGetBooleanv(GL_COLOR_WRITEMASK, s->mask);
    for (int i = 0; i < 20; i++) s->caps[i] = glIsEnabled(snap_caps[i]);
    glGetFloatv(GL_COLOR_CLEAR_VALUE, s->clear);
    GLint active = 0;
    glGetIntegerv(GL_ACTIVE_TEXTURE, &active);
    for (int u = 0; u < 16; u++) {
        glActiveTexture(GL_TEXTURE0 + (GLenum)u);
        glGetIntegerv(GL_TEXTURE_BINDING_2D, &s->tex2d[u]);
        glGetIntegerv(GL_TEXTURE_BINDING_3D, &s->tex3d[u]);
        glGetIntegerv(GL_TEXTURE_BINDING_BUFFER, &s->texbuf[u]);
        glGetIntegerv(GL_SAMPLER_BINDING, &s->sampler[u]);
    }
    glActiveTexture((GLenum)active);
}

/* One engine frame through every entry point on a fresh runtime: create,
 * set_direct, solve, read_radiosity, the volume at points, destroy. */
static int engine_frame(const radm_asset *asset, const float *direct, const float *pos, const float *nrm, size_t points,
                        float *radiosity, float *volume)
{
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_gl *gl = NULL;
    int ok = radm_gl_create(asset, radm_gl_context_get_proc, NULL, &gl, &err) == RADM_OK;
    ok = ok && radm_gl_set_direct(gl, direct, &err) == RADM_OK;
    ok = ok && radm_gl_solve(gl, 0, NULL, &err) == RADM_OK;
    ok = ok && radm_gl_read_radiosity(gl, radiosity, &err) == RADM_OK;
    ok = ok && radm_gl_volume_sample_points(gl, pos, nrm, points, volume, &err) == RADM_OK;
    CHECK_MSG(ok, "a frame failed: %s (%s)", err.message, err.where);
    radm_gl_destroy(gl);
    return ok;
}

/* Every state of the table (issue 28) left set by the engine: the same bits
 * as a clean frame, and the engine's state as it was afterwards. */
static void test_gl_ambient_state(void)
{
    if (!have_context()) return;
    radm_synth_options so = {.n = 200,
                             .m = 180,
                             .channels = 3,
                             .tile_size = 32,
                             .decoder = RADM_BC1_DECODER_MESA,
                             .feed = RADM_FEED_DIRECT,
                             .sparse = 1,
                             .absent = 0.1,
                             .seed = 91};
    loaded l;
    if (!load_synth(&so, &l)) return;
    const uint32_t n = l.asset.meta.patch_count;
    enum { P = 64 };
    float *direct = malloc(sizeof(float) * 3 * n), *clean = malloc(sizeof(float) * 3 * n),
          *got = malloc(sizeof(float) * 3 * n), pos[P * 3], nrm[P * 3], vclean[P * 3], vgot[P * 3];
    uint64_t rng = 17;
    for (size_t i = 0; i < (size_t)n * 3; i++) direct[i] = (float)(3.0 * radm_synth_uniform(&rng));
    const radm_meta *m = &l.asset.meta;
    for (int i = 0; i < P; i++)
        for (int k = 0; k < 3; k++) {
            pos[i * 3 + k] = m->grid_origin[k] + (float)(m->grid_dims[k] * m->voxel_size * radm_synth_uniform(&rng));
            nrm[i * 3 + k] = k == 1 ? 1.0f : 0.0f;
        }
    if (!engine_frame(&l.asset, direct, pos, nrm, P, clean, vclean)) goto out;
    /* the engine's objects: a sampler that mipmaps, a PBO, an FBO, textures */
    GLuint sampler = 0, pbo[2] = {0, 0}, fbo = 0, ftex = 0, tex[3] = {0, 0, 0}, vao = 0;
    glGenSamplers(1, &sampler);
    glSamplerParameteri(sampler, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glSamplerParameteri(sampler, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glGenBuffers(2, pbo);
    glBindBuffer(GL_PIXEL_UNPACK_BUFFER, pbo[0]);
    glBufferData(GL_PIXEL_UNPACK_BUFFER, 1 << 22, NULL, GL_STREAM_DRAW);
    glBindBuffer(GL_PIXEL_PACK_BUFFER, pbo[1]);
    glBufferData(GL_PIXEL_PACK_BUFFER, 1 << 22, NULL, GL_STREAM_READ);
    glBindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);
    glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
    glGenTextures(1, &ftex);
    glBindTexture(GL_TEXTURE_2D, ftex);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, 4, 4, 0, GL_RGBA, GL_UNSIGNED_BYTE, NULL);
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, ftex, 0);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glGenTextures(3, tex);
    glGenVertexArrays(1, &vao);
    const int cases = 20;
    for (int c = 0; c < cases; c++) {
        const char *name = "";
        switch (c) {
        case 0:
            name = "GL_RASTERIZER_DISCARD";
            glEnable(GL_RASTERIZER_DISCARD);
            break;
        case 1:
            name = "glPolygonMode(GL_LINE)";
            glPolygonMode(GL_FRONT_AND_BACK, GL_LINE);
            break;
        case 2:
            name = "GL_UNPACK_SKIP_PIXELS 3";
            glPixelStorei(GL_UNPACK_SKIP_PIXELS, 3);
            break;
        case 3:
            name = "GL_UNPACK_SKIP_ROWS 2";
            glPixelStorei(GL_UNPACK_SKIP_ROWS, 2);
            break;
        case 4:
            name = "GL_UNPACK_SWAP_BYTES";
            glPixelStorei(GL_UNPACK_SWAP_BYTES, GL_TRUE);
            break;
        case 5:
            name = "GL_UNPACK_ROW_LENGTH 7, ALIGNMENT 1";
            glPixelStorei(GL_UNPACK_ROW_LENGTH, 7);
            glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
            break;
        case 6:
            name = "GL_PACK_ROW_LENGTH 5, SKIP_PIXELS 2, ALIGNMENT 8, SWAP_BYTES";
            glPixelStorei(GL_PACK_ROW_LENGTH, 5);
            glPixelStorei(GL_PACK_SKIP_PIXELS, 2);
            glPixelStorei(GL_PACK_ALIGNMENT, 8);
            glPixelStorei(GL_PACK_SWAP_BYTES, GL_TRUE);
            break;
        case 7:
            name = "a mipmapping sampler object on units 0..15";
            for (GLuint u = 0; u < 16; u++) glBindSampler(u, sampler);
            break;
        case 8:
            name = "blending (GL_ONE_MINUS_SRC_ALPHA, GL_ZERO), GL_FUNC_REVERSE_SUBTRACT";
            glEnable(GL_BLEND);
            glBlendFunc(GL_ONE_MINUS_SRC_ALPHA, GL_ZERO);
            glBlendEquation(GL_FUNC_REVERSE_SUBTRACT);
            break;
        case 9:
            name = "scissor 1 x 1";
            glEnable(GL_SCISSOR_TEST);
            glScissor(0, 0, 1, 1);
            break;
        case 10:
            name = "stencil GL_NEVER, depth GL_NEVER, cull front and back";
            glEnable(GL_STENCIL_TEST);
            glStencilFunc(GL_NEVER, 0, 0xff);
            glEnable(GL_DEPTH_TEST);
            glDepthFunc(GL_NEVER);
            glEnable(GL_CULL_FACE);
            glCullFace(GL_FRONT_AND_BACK);
            break;
        case 11:
            name = "GL_CLIP_DISTANCE0..7";
            for (int k = 0; k < 8; k++) glEnable(GL_CLIP_DISTANCE0 + k);
            break;
        case 12:
            name = "colour mask off";
            glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
            break;
        case 13:
            name = "a pixel unpack buffer bound";
            glBindBuffer(GL_PIXEL_UNPACK_BUFFER, pbo[0]);
            break;
        case 14:
            name = "a pixel pack buffer bound";
            glBindBuffer(GL_PIXEL_PACK_BUFFER, pbo[1]);
            break;
        case 15:
            name = "the engine's framebuffer and a 1 x 1 viewport";
            glBindFramebuffer(GL_FRAMEBUFFER, fbo);
            glViewport(0, 0, 1, 1);
            break;
        case 16:
            name = "logic op, sRGB framebuffer, alpha to coverage, polygon offset, sample mask";
            glEnable(GL_COLOR_LOGIC_OP);
            glLogicOp(GL_CLEAR);
            glEnable(GL_FRAMEBUFFER_SRGB);
            glEnable(GL_SAMPLE_ALPHA_TO_COVERAGE);
            glEnable(GL_POLYGON_OFFSET_FILL);
            glEnable(GL_SAMPLE_MASK);
            glSampleMaski(0, 0);
            break;
        case 17:
            name = "the engine's textures on units 0..15, unit 9 active";
            for (GLuint u = 0; u < 16; u++) {
                glActiveTexture(GL_TEXTURE0 + u);
                glBindTexture(GL_TEXTURE_2D, tex[u % 3]);
            }
            glActiveTexture(GL_TEXTURE9);
            break;
        case 18:
            name = "the engine's VAO, array buffer and clear colour";
            glBindVertexArray(vao);
            glBindBuffer(GL_ARRAY_BUFFER, pbo[0]);
            glClearColor(0.25f, 0.5f, 0.75f, 1.0f);
            break;
        default:
            name = "a texture buffer target binding";
            glBindBuffer(GL_TEXTURE_BUFFER, pbo[1]);
            break;
        }
        snapshot before, after;
        take_snapshot(&before);
        memset(got, 0, sizeof(float) * 3 * n);
        memset(vgot, 0, sizeof vgot);
        const int ok = engine_frame(&l.asset, direct, pos, nrm, P, got, vgot);
        take_snapshot(&after);
        CHECK_MSG(ok && memcmp(got, clean, sizeof(float) * 3 * n) == 0, "%s: the radiosity differs (%.3g)", name,
                  compare(clean, got, (size_t)n * 3));
        CHECK_MSG(ok && memcmp(vgot, vclean, sizeof vgot) == 0, "%s: the volume's samples differ (%.3g)", name,
                  compare(vclean, vgot, P * 3));
        CHECK_MSG(memcmp(&before, &after, sizeof before) == 0, "%s: the engine's state was not restored", name);
        CHECK_MSG(glGetError() == GL_NO_ERROR, "%s: a GL error", name);
        /* back to GL's defaults for the next case */
        glDisable(GL_RASTERIZER_DISCARD);
        glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
        for (int i = 0; i < 16; i++) glPixelStorei(snap_store[i], i < 2 ? 4 : 0);
        for (GLuint u = 0; u < 16; u++) {
            glBindSampler(u, 0);
            glActiveTexture(GL_TEXTURE0 + u);
            glBindTexture(GL_TEXTURE_2D, 0);
        }
        glActiveTexture(GL_TEXTURE0);
        for (int i = 0; i < 20; i++) glDisable(snap_caps[i]);
        glBlendFunc(GL_ONE, GL_ZERO);
        glBlendEquation(GL_FUNC_ADD);
        glStencilFunc(GL_ALWAYS, 0, 0xff);
        glDepthFunc(GL_LESS);
        glCullFace(GL_BACK);
        glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
        glLogicOp(GL_COPY);
        glSampleMaski(0, ~0u);
        glBindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);
        glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
        glBindBuffer(GL_ARRAY_BUFFER, 0);
        glBindBuffer(GL_TEXTURE_BUFFER, 0);
        glBindVertexArray(0);
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        glClearColor(0, 0, 0, 0);
    }
    glDeleteSamplers(1, &sampler);
    glDeleteBuffers(2, pbo);
    glDeleteFramebuffers(1, &fbo);
    glDeleteTextures(1, &ftex);
    glDeleteTextures(3, tex);
    glDeleteVertexArrays(1, &vao);
out:
    free(direct);
    free(clean);
    free(got);
    free(l.bytes);
}

/* Context discipline: every call with another context current, or none,
 * is refused with RADM_ERROR_STATE; destroy there deletes nothing of that
 * context's (it deleted 23 of 64 textures and 11 of 16 buffers); a solve
 * before any direct light and NULL handles are refused too. */
static void test_gl_contexts_and_misuse(void)
{
    if (!have_context()) return;
    radm_synth_options so = {.n = 50,
                             .m = 40,
                             .channels = 3,
                             .tile_size = 16,
                             .decoder = RADM_BC1_DECODER_MESA,
                             .feed = RADM_FEED_DIRECT,
                             .seed = 93};
    loaded l;
    if (!load_synth(&so, &l)) return;
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_gl *gl = NULL;
    CHECK_EQ_INT(radm_gl_create(&l.asset, radm_gl_context_get_proc, NULL, &gl, &err), RADM_OK);
    const uint32_t n = l.asset.meta.patch_count;
    float *direct = calloc((size_t)n * 3, sizeof(float)), *out = calloc((size_t)n * 3, sizeof(float));
    float p[3] = {0, 0, 0}, nn[3] = {0, 1, 0}, v[3];
    /* before any direct light: refused, and the same with a NULL handle */
    CHECK_EQ_INT(radm_gl_solve(gl, 0, NULL, &err), RADM_ERROR_STATE);
    CHECK_MSG(strstr(err.message, "radm_gl_set_direct") != NULL, "said: %s", err.message);
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_gl_solve(NULL, 0, NULL, &err), RADM_ERROR_INVALID_ARGUMENT);
    CHECK_EQ_INT(radm_gl_set_direct(gl, NULL, &err), RADM_ERROR_INVALID_ARGUMENT);
    CHECK_EQ_INT(radm_gl_read_radiosity(gl, NULL, &err), RADM_ERROR_INVALID_ARGUMENT);
    CHECK_EQ_INT(radm_gl_create(NULL, radm_gl_context_get_proc, NULL, &gl, &err), RADM_ERROR_INVALID_ARGUMENT);
    CHECK_EQ_INT(radm_gl_volume_sample_points(NULL, p, nn, 1, v, &err), RADM_ERROR_INVALID_ARGUMENT);
    CHECK_EQ_INT(radm_gl_output_texture(NULL), 0);
    CHECK_EQ_INT(radm_gl_set_direct(gl, direct, &err), RADM_OK);
    CHECK_EQ_INT(radm_gl_solve(gl, 0, NULL, &err), RADM_OK);

    /* another, unshared context current, holding objects of its own */
    radm_gl_context *other = NULL;
    CHECK_EQ_INT(radm_gl_context_create(&other, &err), RADM_OK);
    if (other) {
        GLuint tex[64], buf[16];
        glGenTextures(64, tex);
        glGenBuffers(16, buf);
        for (int i = 0; i < 64; i++) glBindTexture(GL_TEXTURE_2D, tex[i]);
        for (int i = 0; i < 16; i++) glBindBuffer(GL_ARRAY_BUFFER, buf[i]);
        glBindTexture(GL_TEXTURE_2D, 0);
        glBindBuffer(GL_ARRAY_BUFFER, 0);
        memset(&err, 0, sizeof err);
        CHECK_EQ_INT(radm_gl_set_direct(gl, direct, &err), RADM_ERROR_STATE);
        CHECK_MSG(strstr(err.message, "another GL context") != NULL, "said: %s", err.message);
        CHECK_EQ_INT(radm_gl_solve(gl, 0, NULL, &err), RADM_ERROR_STATE);
        CHECK_EQ_INT(radm_gl_read_radiosity(gl, out, &err), RADM_ERROR_STATE);
        CHECK_EQ_INT(radm_gl_volume_sample_points(gl, p, nn, 1, v, &err), RADM_ERROR_STATE);
        CHECK_EQ_INT(radm_gl_volume_bind(gl, 0, 0, &err), RADM_ERROR_STATE);
        /* a runtime made in the other context, destroyed in ours below */
        radm_gl *gl2 = NULL;
        CHECK_EQ_INT(radm_gl_create(&l.asset, radm_gl_context_get_proc, NULL, &gl2, &err), RADM_OK);
        radm_gl_destroy(gl); /* deletes nothing here */
        gl = NULL;
        int kept_tex = 0, kept_buf = 0;
        for (int i = 0; i < 64; i++) kept_tex += glIsTexture(tex[i]) == GL_TRUE;
        for (int i = 0; i < 16; i++) kept_buf += glIsBuffer(buf[i]) == GL_TRUE;
        CHECK_MSG(kept_tex == 64 && kept_buf == 16, "destroy in another context deleted %d textures, %d buffers",
                  64 - kept_tex, 16 - kept_buf);
        /* no context at all */
        CHECK_EQ_INT(radm_gl_context_make_current(NULL), 0);
        radm_gl *none = NULL;
        CHECK_EQ_INT(radm_gl_create(&l.asset, radm_gl_context_get_proc, NULL, &none, &err), RADM_ERROR_STATE);
        CHECK(none == NULL);
        memset(&err, 0, sizeof err);
        CHECK_EQ_INT(radm_gl_solve(gl2, 0, NULL, &err), RADM_ERROR_STATE);
        CHECK_MSG(strstr(err.message, "no GL context") != NULL, "said: %s", err.message);
        CHECK_EQ_INT(radm_gl_context_make_current(other), 0);
        CHECK_EQ_INT(radm_gl_set_direct(gl2, direct, &err), RADM_OK);
        CHECK_EQ_INT(radm_gl_solve(gl2, 0, NULL, &err), RADM_OK);
        radm_gl_destroy(gl2);
        glDeleteTextures(64, tex);
        glDeleteBuffers(16, buf);
        radm_gl_context_destroy(other);
        CHECK_EQ_INT(radm_gl_context_make_current(ctx), 0);
    }
    radm_gl_destroy(gl);
    free(direct);
    free(out);
    free(l.bytes);
}

/* One allocator for the whole runtime (issue 28): the file read and parsed,
 * the CPU runtime, its volume, the direct-light helper and the GL runtime
 * all allocate through it; frames allocate nothing; every block is given
 * back; and each of the GL runtime's allocations failing in turn is an
 * out-of-memory error that leaks nothing. */
static void test_gl_one_allocator(void)
{
    if (!have_context()) return;
    radm_synth_options so = {.n = 120,
                             .m = 100,
                             .channels = 3,
                             .tile_size = 32,
                             .decoder = RADM_BC1_DECODER_D3D10,
                             .feed = RADM_FEED_DIRECT,
                             .sparse = 1,
                             .seed = 97};
    loaded l;
    if (!load_synth(&so, &l)) return;
    char path[] = "radm_one_allocator_XXXXXX";
    int fd = mkstemp(path);
    CHECK(fd >= 0);
    if (fd < 0) return;
    CHECK((size_t)write(fd, l.bytes, l.size) == l.size);
    close(fd);
    counting c = {0, 0, -1};
    const radm_allocator al = {count_alloc, count_release, &c};
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_file_bytes bytes;
    radm_asset asset;
    /* a missing file: refused naming it, nothing held */
    CHECK_EQ_INT(radm_file_load_with("no-such-file.radm", &al, 0, &bytes, &asset, &err), RADM_ERROR_IO);
    CHECK_MSG(strstr(err.file, "no-such-file.radm") != NULL, "named: %s", err.file);
    CHECK_EQ_INT(c.live, 0);
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_file_load_with(path, &al, 0, &bytes, &asset, &err), RADM_OK);
    CHECK_MSG(c.calls >= 2, "the read and the parse allocated %ld blocks through the allocator", c.calls);
    radm_runtime *rt = NULL;
    radm_volume *vol = NULL;
    radm_direct *dl = NULL;
    radm_gl *gl = NULL;
    radm_runtime_options ro = {.threads = 2, .allocator = al};
    CHECK_EQ_INT(radm_runtime_create(&asset, &ro, &rt, &err), RADM_OK);
    CHECK_EQ_INT(radm_volume_create(&asset, &al, &vol, &err), RADM_OK);
    CHECK_EQ_INT(radm_direct_create(&asset, &al, &dl, &err), RADM_OK);
    const long before_gl = c.calls;
    CHECK_EQ_INT(radm_gl_create_with(&asset, radm_gl_context_get_proc, NULL, &al, &gl, &err), RADM_OK);
    const long gl_calls = c.calls - before_gl;
    CHECK_MSG(gl_calls >= 5, "the GL runtime allocated %ld blocks through the allocator", gl_calls);
    if (rt && vol && dl && gl) {
        const uint32_t n = asset.meta.patch_count;
        float *direct = calloc((size_t)n * 3, sizeof(float)), *out = calloc((size_t)n * 3, sizeof(float));
        radm_light sun = {
            .type = RADM_LIGHT_DIRECTIONAL, .direction = {0.2f, -1, 0.1f}, .color = {1, 1, 1}, .intensity = 2};
        const long created = c.calls;
        for (int f = 0; f < 3; f++) {
            CHECK_EQ_INT(radm_direct_compute(dl, &sun, 1, RADM_DIRECT_NO_EMISSIVE, direct, &err), RADM_OK);
            CHECK_EQ_INT(radm_runtime_irradiance(rt, direct, out, &err), RADM_OK);
            CHECK_EQ_INT(radm_volume_update(vol, out, &err), RADM_OK);
            CHECK_EQ_INT(radm_gl_set_direct(gl, direct, &err), RADM_OK);
            CHECK_EQ_INT(radm_gl_solve(gl, 0, NULL, &err), RADM_OK);
            CHECK_EQ_INT(radm_gl_read_radiosity(gl, out, &err), RADM_OK);
        }
        CHECK_MSG(c.calls == created, "frames allocated %ld blocks", c.calls - created);
        free(direct);
        free(out);
    }
    radm_gl_destroy(gl);
    radm_direct_destroy(dl);
    radm_volume_destroy(vol);
    radm_runtime_destroy(rt);
    radm_file_release(&bytes);
    CHECK_MSG(c.live == 0, "%ld blocks not given back", c.live);
    /* each GL allocation failing in turn */
    CHECK_EQ_INT(radm_file_load(path, &bytes, &asset, &err), RADM_OK);
    for (long k = 0; k < gl_calls; k++) {
        counting f = {0, 0, k};
        const radm_allocator fal = {count_alloc, count_release, &f};
        radm_gl *g = NULL;
        memset(&err, 0, sizeof err);
        CHECK_EQ_INT(radm_gl_create_with(&asset, radm_gl_context_get_proc, NULL, &fal, &g, &err),
                     RADM_ERROR_OUT_OF_MEMORY);
        CHECK(g == NULL);
        CHECK_MSG(f.live == 0, "GL allocation %ld failing leaks %ld blocks", k, f.live);
    }
    const radm_allocator half = {count_alloc, NULL, &c};
    radm_gl *g = NULL;
    CHECK_EQ_INT(radm_gl_create_with(&asset, radm_gl_context_get_proc, NULL, &half, &g, &err),
                 RADM_ERROR_INVALID_ARGUMENT);
    radm_file_release(&bytes);
    unlink(path);
    free(l.bytes);
}

static void test_gl_release_context(void)
{
    CHECK(ctx != NULL);
    radm_gl_context_destroy(ctx);
    ctx = NULL;
}

/* A file with fine receivers (RCVR): the GL volume gathers D + albedo x
 * irradiance over the receivers' finer grid as radm_volume does, within the
 * half floats' rounding at the receivers' cells and at random points. */
static void test_gl_volume_receivers(void)
{
    if (!have_context()) return;
    radm_synth_options so = {.n = 400,
                             .m = 380,
                             .channels = 3,
                             .tile_size = 32,
                             .decoder = RADM_BC1_DECODER_MESA,
                             .feed = RADM_FEED_DIRECT,
                             .sparse = 1,
                             .seed = 73};
    loaded l;
    if (!load_synth(&so, &l)) return;
    radm_asset a = l.asset;
    const radm_meta *m = &a.meta;
    const uint32_t S = 2, X = m->grid_dims[0] * S, Y = m->grid_dims[1] * S, Z = m->grid_dims[2] * S;
    enum { R = 300 };
    static uint64_t slot[R];
    static uint32_t first[R + 1], patch[R * 3];
    static float weight[R * 3];
    uint64_t rng = 5, at = 0;
    const uint64_t all = (uint64_t)X * Y * Z * 6;
    for (uint32_t r = 0; r < R; r++) {
        at += 1 + (uint64_t)(radm_synth_uniform(&rng) * (double)(2 * all / R - 1));
        slot[r] = at < all ? at : all - R + r;
        first[r] = 3 * r;
        for (int e = 0; e < 3; e++) {
            patch[3 * r + (uint32_t)e] = (uint32_t)e * (m->patch_count / 3) + r % (m->patch_count / 3);
            /* a code of 1/1024, as the file stores it */
            weight[3 * r + (uint32_t)e] =
                (float)(nearbyint(1024.0 * (0.05 + 0.25 * radm_synth_uniform(&rng))) / 1024.0);
        }
    }
    first[R] = 3 * R;
    static uint8_t stream[R * 12 + R * 20];
    a.receiver_count = R;
    a.receiver_subdiv = S;
    a.receiver_rays = 16;
    a.receiver_entries = 3 * R;
    a.receiver_scale = 1024;
    a.receiver_stream = stream;
    a.receiver_stream_size = radm_encode_receivers(R, slot, first, patch, weight, 1024, NULL);
    CHECK(a.receiver_stream_size > 0 && a.receiver_stream_size <= sizeof stream);
    if (!(a.receiver_stream_size > 0 && a.receiver_stream_size <= sizeof stream)) return;
    radm_encode_receivers(R, slot, first, patch, weight, 1024, stream);
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_gl *gl = NULL;
    radm_runtime *rt = NULL;
    radm_volume *vol = NULL;
    CHECK_EQ_INT(radm_gl_create(&a, radm_gl_context_get_proc, NULL, &gl, &err), RADM_OK);
    CHECK_EQ_INT(radm_runtime_create(&a, NULL, &rt, &err), RADM_OK);
    CHECK_EQ_INT(radm_volume_create(&a, NULL, &vol, &err), RADM_OK);
    const uint32_t n = m->patch_count;
    float *direct = malloc(sizeof(float) * 3 * n), *irr = malloc(sizeof(float) * 3 * n);
    enum { P = 2 * R };
    float *pos = malloc(sizeof(float) * 3 * P), *nrm = malloc(sizeof(float) * 3 * P),
          *got = malloc(sizeof(float) * 3 * P);
    if (!gl || !rt || !vol || !direct || !irr || !pos || !nrm || !got) goto out;
    for (size_t i = 0; i < (size_t)n * 3; i++) direct[i] = (float)(2.0 * radm_synth_uniform(&rng));
    CHECK_EQ_INT(radm_runtime_irradiance(rt, direct, irr, &err), RADM_OK);
    CHECK_EQ_INT(radm_volume_update_with(vol, irr, direct, &err), RADM_OK);
    CHECK_EQ_INT(radm_gl_set_direct(gl, direct, &err), RADM_OK);
    CHECK_EQ_INT(radm_gl_solve(gl, 0, NULL, &err), RADM_OK);
    const double h = radm_volume_cell(vol);
    static const float axis_n[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (uint32_t i = 0; i < P; i++) {
        const uint64_t c = slot[i % R] / 6;
        const uint64_t v[3] = {c % X, c / X % Y, c / X / Y};
        /* the first half at the receivers' own cell centres, the rest a little off them */
        const double off = i < R ? 0.5 : 0.2 + 0.6 * radm_synth_uniform(&rng);
        for (int k = 0; k < 3; k++) {
            pos[3 * i + k] = (float)(m->grid_origin[k] + h * ((double)v[k] + off));
            nrm[3 * i + k] = axis_n[slot[i % R] % 6][k];
        }
    }
    CHECK_EQ_INT(radm_gl_volume_sample_points(gl, pos, nrm, P, got, &err), RADM_OK);
    double mean = 0.0, worst = 0.0;
    int nonzero = 0;
    float *want = malloc(sizeof(float) * 3 * P);
    for (uint32_t i = 0; want && i < P; i++) radm_volume_sample(vol, &pos[3 * i], &nrm[3 * i], &want[3 * i]);
    for (uint32_t i = 0; want && i < 3 * P; i++) mean += fabs(want[i]) / (3.0 * P);
    for (uint32_t i = 0; want && i < 3 * P; i++) {
        worst = fmax(worst, fabs((double)got[i] - want[i]) / (mean > 0 ? mean : 1));
        nonzero += want[i] != 0.0f;
    }
    fprintf(stderr, "receivers: GL volume vs radm_volume at %d points: worst %.3g of the mean\n", P, worst);
    CHECK(nonzero > P);
    CHECK_LE(worst, 2e-2);
    free(want);
out:
    free(direct);
    free(irr);
    free(pos);
    free(nrm);
    free(got);
    radm_volume_destroy(vol);
    radm_runtime_destroy(rt);
    radm_gl_destroy(gl);
    free(l.bytes);
}

RADM_TESTS(test_gl_matches_cpu, test_gl_matches_cpu_on_files, test_gl_textures_compressed,
           test_gl_damaged_refused_before_gl, test_gl_missing_s3tc, test_gl_mesa_rule_matches_llvmpipe,
           test_gl_rule_probe, test_gl_volume_matches_cpu, test_gl_volume_receivers, test_gl_ambient_state,
           test_gl_contexts_and_misuse, test_gl_one_allocator, test_gl_release_context)
