/* SHA-256 against the FIPS 180-2 appendix vectors (one block, two blocks,
 * one million 'a'), the empty message, and streaming in uneven pieces. */
#include <string.h>

#include "check.h"
#include "radm_sha256.h"

static void check_hex(const void *data, size_t size, const char *want)
{
    uint8_t d[32];
    char hex[65];
    radm_sha256_digest(data, size, d);
    radm_sha256_hex(d, hex);
    CHECK_EQ_STR(hex, want);
}

static void test_fips_vectors(void)
{
    check_hex("abc", 3, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    const char *two = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
    check_hex(two, strlen(two), "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
    check_hex("", 0, "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

static void test_million_a_streamed(void)
{
    /* Pieces of 1..97 bytes cross every block boundary position. */
    static char buf[1000000];
    memset(buf, 'a', sizeof buf);
    radm_sha256 s;
    radm_sha256_init(&s);
    size_t at = 0, step = 1;
    while (at < sizeof buf) {
        size_t n = step < sizeof buf - at ? step : sizeof buf - at;
        radm_sha256_update(&s, buf + at, n);
        at += n;
        step = step % 97 + 1;
    }
    uint8_t d[32];
    char hex[65];
    radm_sha256_final(&s, d);
    radm_sha256_hex(d, hex);
    CHECK_EQ_STR(hex, "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
    check_hex(buf, sizeof buf, "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

static void test_lengths_55_to_64(void)
{
    /* The padding edge: 55 bytes fit one block, 56 need two. Compare the
     * one-shot digest with byte-at-a-time streaming. */
    char buf[130];
    memset(buf, 'x', sizeof buf);
    for (size_t n = 50; n < sizeof buf; n++) {
        uint8_t a[32], b[32];
        radm_sha256_digest(buf, n, a);
        radm_sha256 s;
        radm_sha256_init(&s);
        for (size_t i = 0; i < n; i++) radm_sha256_update(&s, buf + i, 1);
        radm_sha256_final(&s, b);
        CHECK_MSG(memcmp(a, b, 32) == 0, "length %zu: streamed digest differs", n);
    }
}

static void test_hex_parse(void)
{
    uint8_t d[32], e[32];
    char hex[65];
    radm_sha256_digest("abc", 3, d);
    radm_sha256_hex(d, hex);
    CHECK(radm_sha256_parse_hex(hex, e) && memcmp(d, e, 32) == 0);
    CHECK(radm_sha256_parse_hex("BA7816BF8F01CFEA414140DE5DAE2223B00361A396177A9CB410FF61F20015AD", e) &&
          memcmp(d, e, 32) == 0);
    CHECK(!radm_sha256_parse_hex("ba78", e));
    CHECK(!radm_sha256_parse_hex("zz7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad", e));
}

RADM_TESTS(test_fips_vectors, test_million_a_streamed, test_lengths_55_to_64, test_hex_parse)
