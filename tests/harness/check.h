/* check.h: the project's small test harness (header only).
 *
 * Why not cmocka: the tests here mostly compare numbers against float64
 * references with tolerances and must print both values and the tolerance on
 * failure; they run under AddressSanitizer, where cmocka's setjmp-based
 * recovery gets in the way. A test file is a set of `static void
 * test_x(void)` functions listed in RADM_TESTS(...) at the bottom; a failing
 * CHECK records the failure and the test goes on, so one run shows all.
 *
 *     static void test_add(void) { CHECK_EQ_INT(2 + 2, 4); CHECK_NEAR(x, 1.0, 1e-9); }
 *     RADM_TESTS(test_add)
 *
 * The summary line is "N passed, N failed" (each test counted once). */
#ifndef RADM_CHECK_H
#define RADM_CHECK_H

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int radm_check_failures_; /* failures in the current test */
static int radm_check_skipped_;  /* tests that lacked an optional tool (see REQUIRE) */

#define CHECK_FAIL_(...)                                \
    do {                                                \
        fprintf(stderr, "%s:%d: ", __FILE__, __LINE__); \
        fprintf(stderr, __VA_ARGS__);                   \
        fputc('\n', stderr);                            \
        radm_check_failures_++;                         \
    } while (0)

#define CHECK(cond)                                          \
    do {                                                     \
        if (!(cond)) CHECK_FAIL_("CHECK(%s) failed", #cond); \
    } while (0)

#define CHECK_MSG(cond, ...)                   \
    do {                                       \
        if (!(cond)) CHECK_FAIL_(__VA_ARGS__); \
    } while (0)

#define CHECK_EQ_INT(a, b)                                                          \
    do {                                                                            \
        long long a_ = (long long)(a), b_ = (long long)(b);                         \
        if (a_ != b_) CHECK_FAIL_("%s == %s failed: %lld != %lld", #a, #b, a_, b_); \
    } while (0)

#define CHECK_EQ_STR(a, b)                                                                                    \
    do {                                                                                                      \
        const char *a_ = (a), *b_ = (b);                                                                      \
        if (!a_ || !b_ || strcmp(a_, b_) != 0)                                                                \
            CHECK_FAIL_("%s == %s failed: \"%s\" != \"%s\"", #a, #b, a_ ? a_ : "(null)", b_ ? b_ : "(null)"); \
    } while (0)

/* |a - b| <= tol */
#define CHECK_NEAR(a, b, tol)                                                                                      \
    do {                                                                                                           \
        double a_ = (double)(a), b_ = (double)(b), t_ = (double)(tol);                                             \
        if (!(fabs(a_ - b_) <= t_))                                                                                \
            CHECK_FAIL_("%s ~ %s failed: %.9g vs %.9g (diff %.3g > tol %.3g)", #a, #b, a_, b_, fabs(a_ - b_), t_); \
    } while (0)

/* |a - b| <= rel * max(|a|, |b|) */
#define CHECK_REL(a, b, rel)                                                              \
    do {                                                                                  \
        double a_ = (double)(a), b_ = (double)(b), r_ = (double)(rel);                    \
        double m_ = fabs(a_) > fabs(b_) ? fabs(a_) : fabs(b_);                            \
        if (!(fabs(a_ - b_) <= r_ * m_))                                                  \
            CHECK_FAIL_("%s ~ %s failed: %.9g vs %.9g (rel %.3g > %.3g)", #a, #b, a_, b_, \
                        m_ > 0 ? fabs(a_ - b_) / m_ : 0.0, r_);                           \
    } while (0)

/* a <= b */
#define CHECK_LE(a, b)                                                                \
    do {                                                                              \
        double a_ = (double)(a), b_ = (double)(b);                                    \
        if (!(a_ <= b_)) CHECK_FAIL_("%s <= %s failed: %.9g > %.9g", #a, #b, a_, b_); \
    } while (0)

/* An optional tool or file a test needs (node, xvfb-run, a fixture another
 * tool makes). Present: true. Missing: under CI=true it is a failure that
 * prints the install hint; elsewhere the line says SKIP and the program
 * exits 77 at the end (ctest's SKIP_RETURN_CODE: "Skipped", never "Passed").
 *
 *     if (!REQUIRE(access(xvfb, X_OK) == 0, xvfb, "apt-get install xvfb xauth")) return; */
static inline int radm_require_(int present, const char *what, const char *hint, const char *file, int line)
{
    if (present) return 1;
    const char *ci = getenv("CI");
    if (ci && strcmp(ci, "true") == 0) {
        fprintf(stderr, "%s:%d: %s not found (CI=true: a missing tool fails): %s\n", file, line, what, hint);
        radm_check_failures_++;
    } else {
        printf("SKIP: %s not found: %s\n", what, hint);
        radm_check_skipped_++;
    }
    return 0;
}
#define REQUIRE(present, what, hint) radm_require_((present) ? 1 : 0, (what), (hint), __FILE__, __LINE__)

typedef struct radm_test_case_ {
    const char *name;
    void (*fn)(void);
} radm_test_case_;

static int radm_run_tests_(const radm_test_case_ *tests, int count, int argc, char **argv)
{
    int passed = 0, failed = 0;
    for (int i = 0; i < count; i++) {
        if (argc > 1 && !strstr(tests[i].name, argv[1])) continue;
        radm_check_failures_ = 0;
        tests[i].fn();
        if (radm_check_failures_) {
            failed++;
            fprintf(stderr, "FAIL %s (%d checks)\n", tests[i].name, radm_check_failures_);
        } else {
            passed++;
            fprintf(stderr, "ok   %s\n", tests[i].name);
        }
    }
    printf("%d passed, %d failed\n", passed, failed);
    if (!failed && radm_check_skipped_) {
        printf("SKIP: %d checks lacked an optional tool (see above)\n", radm_check_skipped_);
        return 77;
    }
    return failed ? 1 : 0;
}

#define RADM_TEST_ENTRY_(fn) {#fn, fn},
#define RADM_TESTS_1(a)      RADM_TEST_ENTRY_(a)
#define RADM_TESTS(...)                                                                          \
    int main(int argc, char **argv)                                                              \
    {                                                                                            \
        static const radm_test_case_ tests_[] = {RADM_FOR_EACH_(RADM_TEST_ENTRY_, __VA_ARGS__)}; \
        return radm_run_tests_(tests_, (int)(sizeof tests_ / sizeof tests_[0]), argc, argv);     \
    }

/* Up to 64 tests per file. */
#define RADM_FE_1(m, x)       m(x)
#define RADM_FE_2(m, x, ...)  m(x) RADM_FE_1(m, __VA_ARGS__)
#define RADM_FE_3(m, x, ...)  m(x) RADM_FE_2(m, __VA_ARGS__)
#define RADM_FE_4(m, x, ...)  m(x) RADM_FE_3(m, __VA_ARGS__)
#define RADM_FE_5(m, x, ...)  m(x) RADM_FE_4(m, __VA_ARGS__)
#define RADM_FE_6(m, x, ...)  m(x) RADM_FE_5(m, __VA_ARGS__)
#define RADM_FE_7(m, x, ...)  m(x) RADM_FE_6(m, __VA_ARGS__)
#define RADM_FE_8(m, x, ...)  m(x) RADM_FE_7(m, __VA_ARGS__)
#define RADM_FE_9(m, x, ...)  m(x) RADM_FE_8(m, __VA_ARGS__)
#define RADM_FE_10(m, x, ...) m(x) RADM_FE_9(m, __VA_ARGS__)
#define RADM_FE_11(m, x, ...) m(x) RADM_FE_10(m, __VA_ARGS__)
#define RADM_FE_12(m, x, ...) m(x) RADM_FE_11(m, __VA_ARGS__)
#define RADM_FE_13(m, x, ...) m(x) RADM_FE_12(m, __VA_ARGS__)
#define RADM_FE_14(m, x, ...) m(x) RADM_FE_13(m, __VA_ARGS__)
#define RADM_FE_15(m, x, ...) m(x) RADM_FE_14(m, __VA_ARGS__)
#define RADM_FE_16(m, x, ...) m(x) RADM_FE_15(m, __VA_ARGS__)
#define RADM_FE_17(m, x, ...) m(x) RADM_FE_16(m, __VA_ARGS__)
#define RADM_FE_18(m, x, ...) m(x) RADM_FE_17(m, __VA_ARGS__)
#define RADM_FE_19(m, x, ...) m(x) RADM_FE_18(m, __VA_ARGS__)
#define RADM_FE_20(m, x, ...) m(x) RADM_FE_19(m, __VA_ARGS__)
#define RADM_FE_21(m, x, ...) m(x) RADM_FE_20(m, __VA_ARGS__)
#define RADM_FE_22(m, x, ...) m(x) RADM_FE_21(m, __VA_ARGS__)
#define RADM_FE_23(m, x, ...) m(x) RADM_FE_22(m, __VA_ARGS__)
#define RADM_FE_24(m, x, ...) m(x) RADM_FE_23(m, __VA_ARGS__)
#define RADM_FE_25(m, x, ...) m(x) RADM_FE_24(m, __VA_ARGS__)
#define RADM_FE_26(m, x, ...) m(x) RADM_FE_25(m, __VA_ARGS__)
#define RADM_FE_27(m, x, ...) m(x) RADM_FE_26(m, __VA_ARGS__)
#define RADM_FE_28(m, x, ...) m(x) RADM_FE_27(m, __VA_ARGS__)
#define RADM_FE_29(m, x, ...) m(x) RADM_FE_28(m, __VA_ARGS__)
#define RADM_FE_30(m, x, ...) m(x) RADM_FE_29(m, __VA_ARGS__)
#define RADM_FE_31(m, x, ...) m(x) RADM_FE_30(m, __VA_ARGS__)
#define RADM_FE_32(m, x, ...) m(x) RADM_FE_31(m, __VA_ARGS__)
#define RADM_FE_33(m, x, ...) m(x) RADM_FE_32(m, __VA_ARGS__)
#define RADM_FE_34(m, x, ...) m(x) RADM_FE_33(m, __VA_ARGS__)
#define RADM_FE_35(m, x, ...) m(x) RADM_FE_34(m, __VA_ARGS__)
#define RADM_FE_36(m, x, ...) m(x) RADM_FE_35(m, __VA_ARGS__)
#define RADM_FE_37(m, x, ...) m(x) RADM_FE_36(m, __VA_ARGS__)
#define RADM_FE_38(m, x, ...) m(x) RADM_FE_37(m, __VA_ARGS__)
#define RADM_FE_39(m, x, ...) m(x) RADM_FE_38(m, __VA_ARGS__)
#define RADM_FE_40(m, x, ...) m(x) RADM_FE_39(m, __VA_ARGS__)
#define RADM_FE_41(m, x, ...) m(x) RADM_FE_40(m, __VA_ARGS__)
#define RADM_FE_42(m, x, ...) m(x) RADM_FE_41(m, __VA_ARGS__)
#define RADM_FE_43(m, x, ...) m(x) RADM_FE_42(m, __VA_ARGS__)
#define RADM_FE_44(m, x, ...) m(x) RADM_FE_43(m, __VA_ARGS__)
#define RADM_FE_45(m, x, ...) m(x) RADM_FE_44(m, __VA_ARGS__)
#define RADM_FE_46(m, x, ...) m(x) RADM_FE_45(m, __VA_ARGS__)
#define RADM_FE_47(m, x, ...) m(x) RADM_FE_46(m, __VA_ARGS__)
#define RADM_FE_48(m, x, ...) m(x) RADM_FE_47(m, __VA_ARGS__)
#define RADM_FE_49(m, x, ...) m(x) RADM_FE_48(m, __VA_ARGS__)
#define RADM_FE_50(m, x, ...) m(x) RADM_FE_49(m, __VA_ARGS__)
#define RADM_FE_51(m, x, ...) m(x) RADM_FE_50(m, __VA_ARGS__)
#define RADM_FE_52(m, x, ...) m(x) RADM_FE_51(m, __VA_ARGS__)
#define RADM_FE_53(m, x, ...) m(x) RADM_FE_52(m, __VA_ARGS__)
#define RADM_FE_54(m, x, ...) m(x) RADM_FE_53(m, __VA_ARGS__)
#define RADM_FE_55(m, x, ...) m(x) RADM_FE_54(m, __VA_ARGS__)
#define RADM_FE_56(m, x, ...) m(x) RADM_FE_55(m, __VA_ARGS__)
#define RADM_FE_57(m, x, ...) m(x) RADM_FE_56(m, __VA_ARGS__)
#define RADM_FE_58(m, x, ...) m(x) RADM_FE_57(m, __VA_ARGS__)
#define RADM_FE_59(m, x, ...) m(x) RADM_FE_58(m, __VA_ARGS__)
#define RADM_FE_60(m, x, ...) m(x) RADM_FE_59(m, __VA_ARGS__)
#define RADM_FE_61(m, x, ...) m(x) RADM_FE_60(m, __VA_ARGS__)
#define RADM_FE_62(m, x, ...) m(x) RADM_FE_61(m, __VA_ARGS__)
#define RADM_FE_63(m, x, ...) m(x) RADM_FE_62(m, __VA_ARGS__)
#define RADM_FE_64(m, x, ...) m(x) RADM_FE_63(m, __VA_ARGS__)
#define RADM_FE_PICK_(_1, _2, _3, _4, _5, _6, _7, _8, _9, _10, _11, _12, _13, _14, _15, _16, _17, _18, _19, _20, _21, \
                      _22, _23, _24, _25, _26, _27, _28, _29, _30, _31, _32, _33, _34, _35, _36, _37, _38, _39, _40,  \
                      _41, _42, _43, _44, _45, _46, _47, _48, _49, _50, _51, _52, _53, _54, _55, _56, _57, _58, _59,  \
                      _60, _61, _62, _63, _64, N, ...)                                                                \
    N
#define RADM_FOR_EACH_(m, ...)                                                                                       \
    RADM_FE_PICK_(__VA_ARGS__, RADM_FE_64, RADM_FE_63, RADM_FE_62, RADM_FE_61, RADM_FE_60, RADM_FE_59, RADM_FE_58,   \
                  RADM_FE_57, RADM_FE_56, RADM_FE_55, RADM_FE_54, RADM_FE_53, RADM_FE_52, RADM_FE_51, RADM_FE_50,    \
                  RADM_FE_49, RADM_FE_48, RADM_FE_47, RADM_FE_46, RADM_FE_45, RADM_FE_44, RADM_FE_43, RADM_FE_42,    \
                  RADM_FE_41, RADM_FE_40, RADM_FE_39, RADM_FE_38, RADM_FE_37, RADM_FE_36, RADM_FE_35, RADM_FE_34,    \
                  RADM_FE_33, RADM_FE_32, RADM_FE_31, RADM_FE_30, RADM_FE_29, RADM_FE_28, RADM_FE_27, RADM_FE_26,    \
                  RADM_FE_25, RADM_FE_24, RADM_FE_23, RADM_FE_22, RADM_FE_21, RADM_FE_20, RADM_FE_19, RADM_FE_18,    \
                  RADM_FE_17, RADM_FE_16, RADM_FE_15, RADM_FE_14, RADM_FE_13, RADM_FE_12, RADM_FE_11, RADM_FE_10,    \
                  RADM_FE_9, RADM_FE_8, RADM_FE_7, RADM_FE_6, RADM_FE_5, RADM_FE_4, RADM_FE_3, RADM_FE_2, RADM_FE_1) \
    (m, __VA_ARGS__)

#endif
