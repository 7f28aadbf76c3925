/* test_bc1.c: the BC1 decoders against hand-computed texels (every rule,
 * both modes, c0 > c1, c0 == c1, c0 < c1), the encoders' round trips, and the
 * log code's edge cases. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "radm/bc1.h"
#include "radm_compress.h"
#include "radm/logcode.h"

static const radm_bc1_decoder rules[4] = {RADM_BC1_DECODER_D3D10, RADM_BC1_DECODER_NVIDIA, RADM_BC1_DECODER_AMD,
                                          RADM_BC1_DECODER_MESA};

/* A block with endpoints c0, c1 whose texels 0..3 use indices 0..3 and the
 * rest index 0. */
static void make_block(uint16_t c0, uint16_t c1, uint8_t b[8])
{
    b[0] = (uint8_t)c0;
    b[1] = (uint8_t)(c0 >> 8);
    b[2] = (uint8_t)c1;
    b[3] = (uint8_t)(c1 >> 8);
    b[4] = 0xE4;
    b[5] = 0;
    b[6] = 0;
    b[7] = 0; /* texel t < 4 -> index t */
}

static void expect_palette(uint16_t c0, uint16_t c1, radm_bc1_decoder rule, const uint8_t want[4][3])
{
    uint8_t b[8], out[16][3], one[3];
    make_block(c0, c1, b);
    radm_bc1_decode_block(b, rule, out);
    for (int t = 0; t < 4; t++)
        for (int k = 0; k < 3; k++)
            CHECK_MSG(out[t][k] == want[t][k], "rule %s c0 %04x c1 %04x index %d channel %d: %d, want %d",
                      radm_bc1_decoder_name(rule), c0, c1, t, k, out[t][k], want[t][k]);
    for (unsigned t = 0; t < 16; t++) {
        radm_bc1_decode_texel(b, rule, t, one);
        CHECK(memcmp(one, out[t], 3) == 0);
    }
    for (int t = 4; t < 16; t++) CHECK(memcmp(out[t], out[0], 3) == 0);
}

/* c0 = pure red (31,0,0) > c1 = pure blue (0,0,31): 4-colour mode. */
static void test_four_colour_red_blue(void)
{
    const uint8_t d3d[4][3] = {{255, 0, 0}, {0, 0, 255}, {170, 0, 85}, {85, 0, 170}};
    const uint8_t nv[4][3] = {{255, 0, 0}, {0, 0, 255}, {170, 0, 85}, {85, 0, 170}};
    const uint8_t amd[4][3] = {{255, 0, 0}, {0, 0, 255}, {171, 0, 84}, {84, 0, 171}};
    const uint8_t mesa[4][3] = {{255, 0, 0}, {0, 0, 255}, {170, 0, 84}, {85, 0, 169}};
    expect_palette(0xF800, 0x001F, RADM_BC1_DECODER_D3D10, d3d);
    expect_palette(0xF800, 0x001F, RADM_BC1_DECODER_NVIDIA, nv);
    expect_palette(0xF800, 0x001F, RADM_BC1_DECODER_AMD, amd);
    expect_palette(0xF800, 0x001F, RADM_BC1_DECODER_MESA, mesa);
}

/* Green 63 vs green 10 (expanded 255 and 40): the rules differ in green. */
static void test_four_colour_green(void)
{
    const uint8_t d3d[4][3] = {{0, 255, 0}, {0, 40, 0}, {0, 183, 0}, {0, 112, 0}};
    const uint8_t nv[4][3] = {{0, 255, 0}, {0, 40, 0}, {0, 188, 0}, {0, 107, 0}};
    const uint8_t amd[4][3] = {{0, 255, 0}, {0, 40, 0}, {0, 184, 0}, {0, 111, 0}};
    const uint8_t mesa[4][3] = {{0, 255, 0}, {0, 40, 0}, {0, 183, 0}, {0, 112, 0}};
    expect_palette(0x07E0, 0x0140, RADM_BC1_DECODER_D3D10, d3d);
    expect_palette(0x07E0, 0x0140, RADM_BC1_DECODER_NVIDIA, nv);
    expect_palette(0x07E0, 0x0140, RADM_BC1_DECODER_AMD, amd);
    expect_palette(0x07E0, 0x0140, RADM_BC1_DECODER_MESA, mesa);
}

/* c0 = red 0 < c1 = red 5 (expanded 41): 3-colour mode, index 3 black. */
static void test_three_colour(void)
{
    const uint8_t d3d[4][3] = {{0, 0, 0}, {41, 0, 0}, {21, 0, 0}, {0, 0, 0}};
    const uint8_t nv[4][3] = {{0, 0, 0}, {41, 0, 0}, {20, 0, 0}, {0, 0, 0}};
    const uint8_t amd[4][3] = {{0, 0, 0}, {41, 0, 0}, {21, 0, 0}, {0, 0, 0}};
    expect_palette(0x0000, 0x2800, RADM_BC1_DECODER_D3D10, d3d);
    expect_palette(0x0000, 0x2800, RADM_BC1_DECODER_NVIDIA, nv);
    expect_palette(0x0000, 0x2800, RADM_BC1_DECODER_AMD, amd);
    expect_palette(0x0000, 0x2800, RADM_BC1_DECODER_MESA, amd);
    /* green 10 < green 63 (40 and 255): midpoint 148 on every rule; index 3 black */
    const uint8_t g[4][3] = {{0, 40, 0}, {0, 255, 0}, {0, 148, 0}, {0, 0, 0}};
    for (int r = 0; r < 4; r++) expect_palette(0x0140, 0x07E0, rules[r], g);
}

/* c0 == c1 is 3-colour mode: indices 0, 1, 2 the colour, index 3 black. */
static void test_equal_endpoints(void)
{
    const uint16_t c = (uint16_t)((20 << 11) | (33 << 5) | 7); /* 165, 134, 57 */
    const uint8_t want[4][3] = {{165, 134, 57}, {165, 134, 57}, {165, 134, 57}, {0, 0, 0}};
    for (int r = 0; r < 4; r++) expect_palette(c, c, rules[r], want);
}

static void test_invalid_rule_and_names(void)
{
    uint8_t b[8], out[16][3];
    make_block(0xF800, 0x001F, b);
    memset(out, 7, sizeof out);
    radm_bc1_decode_block(b, RADM_BC1_DECODER_INVALID, out);
    CHECK_EQ_INT(out[0][0], 0);
    CHECK_EQ_STR(radm_bc1_decoder_name(RADM_BC1_DECODER_MESA), "mesa");
    CHECK_EQ_STR(radm_bc1_decoder_name(99), "invalid");
    CHECK(!radm_bc1_decoder_valid(0));
    CHECK(radm_bc1_decoder_valid(4));
    CHECK(!radm_bc1_decoder_valid(5));
}

static void tables_for(float tab[3][256], float vmax, float L)
{
    for (int k = 0; k < 3; k++) radm_logcode_table(vmax, L, tab[k]);
}

/* Constant blocks of representable codes come back exactly from every
 * encoder under every rule; an all-zero block decodes to exact zeros. */
static void test_encode_constant(void)
{
    static const radm_bc1_encoder enc[3] = {RADM_BC1_ENCODER_STB, RADM_BC1_ENCODER_SQUISH, RADM_BC1_ENCODER_RADM};
    static const uint8_t consts[4][3] = {{0, 0, 0}, {255, 255, 255}, {132, 101, 74}, {8, 4, 255}};
    float tab[3][256];
    const float w[3] = {1, 1, 1};
    tables_for(tab, 1.0f, 12.0f);
    for (int e = 0; e < 3; e++)
        for (int r = 0; r < 4; r++)
            for (int c = 0; c < 4; c++) {
                uint8_t codes[16][3], blk[8], out[16][3];
                float lin[16][3];
                for (int t = 0; t < 16; t++)
                    for (int k = 0; k < 3; k++) {
                        codes[t][k] = consts[c][k];
                        lin[t][k] = tab[k][consts[c][k]];
                    }
                CHECK_EQ_INT(radm_bc1_encode_block(enc[e], rules[r], (const uint8_t(*)[3])codes, (const float(*)[3])lin,
                                                   tab, w, NULL, blk),
                             RADM_OK);
                radm_bc1_decode_block(blk, rules[r], out);
                for (int t = 0; t < 16; t++)
                    for (int k = 0; k < 3; k++)
                        CHECK_MSG(out[t][k] == consts[c][k], "encoder %s rule %s const %d: %d want %d",
                                  radm_bc1_encoder_name(enc[e]), radm_bc1_decoder_name(rules[r]), c, out[t][k],
                                  consts[c][k]);
            }
}

/* A smooth gradient: every encoder stays within a few codes; the radm
 * encoder's linear-domain error is no worse than stb's it starts from. */
static void test_encode_gradient(void)
{
    float tab[3][256];
    const float w[3] = {1, 1, 1};
    tables_for(tab, 1.0f, 12.0f);
    uint8_t codes[16][3];
    float lin[16][3];
    for (int t = 0; t < 16; t++) {
        int x = t % 4, y = t / 4;
        codes[t][0] = (uint8_t)(120 + 6 * x + 3 * y);
        codes[t][1] = (uint8_t)(140 + 5 * x + 4 * y);
        codes[t][2] = (uint8_t)(100 + 4 * x + 6 * y);
        for (int k = 0; k < 3; k++) lin[t][k] = tab[k][codes[t][k]];
    }
    for (int r = 0; r < 4; r++) {
        double err[4] = {0, 0, 0, 0}; /* squared error + squared row sums: the radm objective */
        for (int e = 1; e <= 3; e++) {
            uint8_t blk[8], out[16][3];
            CHECK_EQ_INT(radm_bc1_encode_block((radm_bc1_encoder)e, rules[r], (const uint8_t(*)[3])codes,
                                               (const float(*)[3])lin, tab, w, NULL, blk),
                         RADM_OK);
            radm_bc1_decode_block(blk, rules[r], out);
            int worst = 0;
            double rows[4][3] = {{0}};
            for (int t = 0; t < 16; t++)
                for (int k = 0; k < 3; k++) {
                    int d = abs((int)out[t][k] - (int)codes[t][k]);
                    worst = d > worst ? d : worst;
                    double le = tab[k][out[t][k]] - lin[t][k];
                    err[e] += le * le;
                    rows[t / 4][k] += le;
                }
            for (int y = 0; y < 4; y++)
                for (int k = 0; k < 3; k++) err[e] += rows[y][k] * rows[y][k];
            CHECK_MSG(worst <= 8, "encoder %d rule %s: worst code error %d > 8", e, radm_bc1_decoder_name(rules[r]),
                      worst);
        }
        CHECK_MSG(err[3] <= err[1] * 1.0000001, "radm %g worse than stb %g", err[3], err[1]);
    }
}

/* A block mixing exact zeros with values: the radm encoder keeps the zeros
 * exact through the 3-colour mode's black. */
static void test_encode_zeros_exact(void)
{
    float tab[3][256];
    const float w[3] = {1, 1, 1};
    tables_for(tab, 1.0f, 12.0f);
    uint8_t codes[16][3];
    float lin[16][3];
    for (int t = 0; t < 16; t++)
        for (int k = 0; k < 3; k++) {
            codes[t][k] = (t % 3 == 0) ? 0 : (uint8_t)(200 + t);
            lin[t][k] = tab[k][codes[t][k]];
        }
    for (int r = 0; r < 4; r++) {
        uint8_t blk[8], out[16][3];
        radm_bc1_encode_block(RADM_BC1_ENCODER_RADM, rules[r], (const uint8_t(*)[3])codes, (const float(*)[3])lin, tab,
                              w, NULL, blk);
        radm_bc1_decode_block(blk, rules[r], out);
        for (int t = 0; t < 16; t += 3)
            CHECK_MSG(out[t][0] == 0 && out[t][1] == 0 && out[t][2] == 0, "rule %s texel %d not zero",
                      radm_bc1_decoder_name(rules[r]), t);
    }
}

/* Digest (FNV-1a) of the radm encoder's bytes over pseudo-random smooth
 * blocks with column weights, every rule, grey and colour weights. */
static unsigned long long radm_digest(int sse2_only)
{
    float tab[3][256];
    tables_for(tab, 1.0f, 9.0f);
    unsigned long long h = 1469598103934665603ull;
    uint32_t st = 12345u;
    for (int b = 0; b < 400; b++) {
        uint8_t codes[16][3];
        float lin[16][3], cw[4];
        int base[3], slope[3];
        for (int k = 0; k < 3; k++) {
            st = st * 1664525u + 1013904223u;
            base[k] = 40 + (int)(st >> 25);
            st = st * 1664525u + 1013904223u;
            slope[k] = (int)(st >> 28) - 8;
        }
        for (int x = 0; x < 4; x++) {
            st = st * 1664525u + 1013904223u;
            cw[x] = (float)(st >> 24) / 64.0f;
        }
        for (int t = 0; t < 16; t++)
            for (int k = 0; k < 3; k++) {
                st = st * 1664525u + 1013904223u;
                int c = base[k] + slope[k] * (t % 4 + t / 4) + (int)(st >> 30);
                codes[t][k] = (uint8_t)(b % 7 == 0 && t % 5 == 0 ? 0 : c < 1 ? 1 : c > 255 ? 255 : c);
                /* the exact value lies between this code and the next */
                lin[t][k] = codes[t][k]
                                ? tab[k][codes[t][k]] +
                                      0.3f * (tab[k][codes[t][k] < 255 ? codes[t][k] + 1 : 255] - tab[k][codes[t][k]])
                                : 0.0f;
            }
        const float w_colour[3] = {1, 1, 1}, w_grey[3] = {0, 1, 0};
        uint8_t blk[8];
        CHECK_EQ_INT(radm_bc1_encode_block_paths(RADM_BC1_ENCODER_RADM, rules[b % 4], (const uint8_t(*)[3])codes,
                                                 (const float(*)[3])lin, tab, b % 3 ? w_colour : w_grey,
                                                 b % 5 ? cw : NULL, sse2_only, blk),
                     RADM_OK);
        for (int i = 0; i < 8; i++) h = (h ^ blk[i]) * 1099511628211ull;
    }
    return h;
}

/* The radm encoder's SSE2 and AVX2 cost paths give the same bytes (where
 * the CPU has no AVX2 both runs take the SSE2 path). */
static void test_encode_paths_agree(void)
{
    const unsigned long long fast = radm_digest(0), portable = radm_digest(1);
    CHECK_MSG(portable == fast, "SSE2 digest %016llx, default path %016llx", portable, fast);
}

static void test_logcode_decode(void)
{
    float tab[256];
    radm_logcode_table(2.0f, 25.0f, tab);
    CHECK(tab[0] == 0.0f);
    CHECK(tab[255] == 2.0f);
    CHECK_NEAR(tab[1], 2.0 * exp(-25.0 * 254.0 / 255.0), 1e-6 * tab[1]);
    CHECK_NEAR(tab[128], 2.0 * exp((128.0 / 255.0 - 1.0) * 25.0), 1e-6 * tab[128]);
    for (int q = 0; q < 256; q++) CHECK(tab[q] == radm_logcode_decode((uint8_t)q, 2.0f, 25.0f));
    for (int q = 1; q < 256; q++) CHECK(tab[q] > tab[q - 1]);
    radm_logcode_table(NAN, 25.0f, tab);
    CHECK(tab[200] == 0.0f);
    radm_logcode_table(1.0f, -1.0f, tab);
    CHECK(tab[255] == 0.0f);
}

static void test_logcode_encode_edges(void)
{
    int above, below, flushed;
    const float vmax = 0.5f, L = 10.0f;
    CHECK_EQ_INT(radm_logcode_encode(0.0f, vmax, L, &above, &below, &flushed), 0);
    CHECK(!above && !below && !flushed);
    CHECK_EQ_INT(radm_logcode_encode(vmax, vmax, L, &above, &below, &flushed), 255);
    CHECK(!above);
    CHECK_EQ_INT(radm_logcode_encode(3.0f * vmax, vmax, L, &above, &below, &flushed), 255);
    CHECK(above);
    float v1 = radm_logcode_decode(1, vmax, L);
    CHECK_EQ_INT(radm_logcode_encode(0.7f * v1, vmax, L, &above, &below, &flushed), 1);
    CHECK(below && !flushed);
    CHECK_EQ_INT(radm_logcode_encode(0.3f * v1, vmax, L, &above, &below, &flushed), 0);
    CHECK(below && flushed);
    CHECK_EQ_INT(radm_logcode_encode(-1.0f, vmax, L, NULL, NULL, NULL), 0);
    /* round trip: about half a code step in the log domain */
    for (int i = 0; i < 1000; i++) {
        float v = vmax * (float)exp(-L * (i + 0.5) / 1001.0);
        int lo;
        uint8_t q = radm_logcode_encode(v, vmax, L, NULL, &lo, NULL);
        if (lo) continue; /* below the range: checked above */
        double d = fabs(log(radm_logcode_decode(q, vmax, L) / v));
        /* nearest in the linear domain: a little over half a log step */
        CHECK_MSG(d <= 0.52 * L / 255.0, "v %g q %d log error %g", v, q, d);
    }
}

/* The reference the bracket search must reproduce: the code from the log
 * (floor of the log-domain position), then the nearer of the two levels in
 * the linear domain; below code 1, 1 or 0 by the half-way value. */
static uint8_t logcode_by_log(float v, float vmax, float L)
{
    if (!(v > 0.0f)) return 0;
    if (v >= vmax) return 255;
    double x = 255.0 * (log((double)v / (double)vmax) / (double)L + 1.0);
    if (x < 1.0) return (double)v < 0.5 * (double)vmax * exp((1.0 / 255.0 - 1.0) * (double)L) ? 0 : 1;
    int q = (int)floor(x);
    if (q >= 255) return 255;
    double lo = (double)vmax * exp(((double)q / 255.0 - 1.0) * (double)L);
    double hi = (double)vmax * exp(((double)(q + 1) / 255.0 - 1.0) * (double)L);
    return (uint8_t)((double)v - lo <= hi - (double)v ? q : q + 1);
}

static void test_logcode_coder_matches_log(void)
{
    /* ranges from the fitted ones (a few) to the paper's and wider, vmax
     * over many decades; values log-uniform over and past the range, and
     * every level and midpoint exactly, where a rough first guess is most
     * likely to be off by one */
    const float vmaxes[] = {1e-6f, 3.7e-3f, 0.5f, 1.0f, 42.0f};
    const float Ls[] = {0.75f, 4.0f, 13.3f, 25.0f, 60.0f};
    uint32_t seed = 12345u, bad = 0, n = 0;
    for (size_t a = 0; a < sizeof vmaxes / sizeof *vmaxes; a++)
        for (size_t b = 0; b < sizeof Ls / sizeof *Ls; b++) {
            const float vmax = vmaxes[a], L = Ls[b];
            radm_logcode_coder c, off_hi, off_lo;
            radm_logcode_coder_init(&c, vmax, L);
            CHECK(c.valid);
            /* the guess only starts the search: guesses codes too high or
             * too low must give the same codes */
            off_hi = c;
            off_hi.guess_b += 7.0f;
            off_lo = c;
            off_lo.guess_b -= 7.0f;
            off_lo.guess_a *= 1.05f;
            for (int i = 0; i < 20000; i++) {
                seed = seed * 1664525u + 1013904223u;
                double u = (double)(seed >> 8) / 16777216.0; /* [0, 1) */
                float v = (float)((double)vmax * exp(-(double)L * 1.3 * u + 0.1 * (double)L / 255.0));
                uint8_t want = logcode_by_log(v, vmax, L);
                bad += radm_logcode_encode_with(&c, v, NULL, NULL, NULL) != want;
                bad += radm_logcode_encode(v, vmax, L, NULL, NULL, NULL) != want;
                bad += radm_logcode_encode_with(&off_hi, v, NULL, NULL, NULL) != want;
                bad += radm_logcode_encode_with(&off_lo, v, NULL, NULL, NULL) != want;
                n += 4;
            }
            for (int q = 1; q < 255; q++) {
                float lv = (float)c.level[q], mid = (float)(0.5 * (c.level[q] + c.level[q + 1]));
                const float vs[4] = {lv, nextafterf(lv, 0.0f), mid, nextafterf(mid, INFINITY)};
                for (int k = 0; k < 4; k++) {
                    bad += radm_logcode_encode_with(&c, vs[k], NULL, NULL, NULL) != logcode_by_log(vs[k], vmax, L);
                    n++;
                }
            }
        }
    CHECK_MSG(bad == 0, "%u of %u codes differ from the log reference", bad, n);
    /* a coder for an unusable range encodes every value as 0 */
    radm_logcode_coder c;
    radm_logcode_coder_init(&c, NAN, 25.0f);
    CHECK(!c.valid);
    CHECK_EQ_INT(radm_logcode_encode_with(&c, 0.5f, NULL, NULL, NULL), 0);
    radm_logcode_coder_init(&c, 1.0f, 0.0f);
    CHECK_EQ_INT(radm_logcode_encode_with(&c, 0.5f, NULL, NULL, NULL), 0);
}

RADM_TESTS(test_four_colour_red_blue, test_four_colour_green, test_three_colour, test_equal_endpoints,
           test_invalid_rule_and_names, test_encode_constant, test_encode_gradient, test_encode_zeros_exact,
           test_encode_paths_agree, test_logcode_decode, test_logcode_encode_edges, test_logcode_coder_matches_log)
