/*
 * C tests of include/attitude.h, compiled with the system C compiler by tests/c_api.rs.
 *
 *   test_api SAMPLES.txt OUT_DIR
 *
 * 1. Checks every function of every object type: results, bad arguments (NULL, uninitialized,
 *    misaligned, wrong object type, out-of-range settings, non-finite values), reset, and that a
 *    saved state restored into a fresh object continues bit for bit.
 * 2. Runs each filter (robust, mahony, madgwick) in float and double with default settings over
 *    SAMPLES.txt (rows of hex IEEE-754 bits written by the Rust test: dt, gyr xyz, acc xyz, mag xyz,
 *    has_acc, has_mag) and writes OUT_DIR/<filter>_<f32|f64>.txt: per row the status and the
 *    quaternion bits, and OUT_DIR/robust_sigma_<f32|f64>.txt: per row the bits of the robust
 *    filter's sigma_tilt_rad and sigma_heading_rad; the Rust test compares both with the Rust
 *    filters.
 *
 * 3. Feeds GNSS to the robust filter in a closed-form coordinated turn (aided_turn): the
 *    inclination is better with it.
 *
 * Exit status 0 only when every check passed.
 */
#include "attitude.h"

#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int failures = 0;
static int checks = 0;

#define CHECK(cond)                                                            \
    do {                                                                       \
        checks++;                                                              \
        if (!(cond)) {                                                         \
            failures++;                                                        \
            fprintf(stderr, "%s:%d (%s): check failed: %s\n", __FILE__, __LINE__, __func__, \
                    #cond);                                                    \
        }                                                                      \
    } while (0)

#define CHECK_EQ(a, b)                                                         \
    do {                                                                       \
        long long va_ = (long long)(a), vb_ = (long long)(b);                  \
        checks++;                                                              \
        if (va_ != vb_) {                                                      \
            failures++;                                                        \
            fprintf(stderr, "%s:%d: %s == %lld, expected %s == %lld\n",        \
                    __FILE__, __LINE__, #a, va_, #b, vb_);                     \
        }                                                                      \
    } while (0)

typedef struct {
    double dt, gyr[3], acc[3], mag[3];
    int has_acc, has_mag;
} Sample;

static double bits_to_double(uint64_t b) {
    double d;
    memcpy(&d, &b, sizeof d);
    return d;
}

static Sample *read_samples(const char *path, size_t *n_out) {
    FILE *f = fopen(path, "r");
    if (!f) {
        perror(path);
        exit(2);
    }
    size_t cap = 1024, n = 0;
    Sample *s = malloc(cap * sizeof *s);
    uint64_t b[10];
    int ha, hm;
    while (fscanf(f,
                  "%" SCNx64 " %" SCNx64 " %" SCNx64 " %" SCNx64 " %" SCNx64 " %" SCNx64
                  " %" SCNx64 " %" SCNx64 " %" SCNx64 " %" SCNx64 " %d %d",
                  &b[0], &b[1], &b[2], &b[3], &b[4], &b[5], &b[6], &b[7], &b[8], &b[9], &ha,
                  &hm) == 12) {
        if (n == cap) {
            cap *= 2;
            s = realloc(s, cap * sizeof *s);
        }
        s[n].dt = bits_to_double(b[0]);
        for (int k = 0; k < 3; k++) {
            s[n].gyr[k] = bits_to_double(b[1 + k]);
            s[n].acc[k] = bits_to_double(b[4 + k]);
            s[n].mag[k] = bits_to_double(b[7 + k]);
        }
        s[n].has_acc = ha;
        s[n].has_mag = hm;
        n++;
    }
    fclose(f);
    *n_out = n;
    return s;
}

static uint64_t bits64(double d) {
    uint64_t b;
    memcpy(&b, &d, sizeof b);
    return b;
}

static uint32_t bits32(float x) {
    uint32_t b;
    memcpy(&b, &x, sizeof b);
    return b;
}

/* Samples as float (rounded to nearest, like Rust's `as f32`). */
static void to_f32(const double *in, float *out) {
    for (int k = 0; k < 3; k++) out[k] = (float)in[k];
}

/* ---- Per filter and precision: every function, then the run over the samples. ---- */

#define FILTER_TESTS(NAME, OBJ, SETTINGS, T, P, STATE_SIZE, SAMPLE_VEC, PRINT_BITS, RESTORE_TOL)   \
    static void NAME##_##P##_check(const Sample *smp, size_t n) {                                        \
        OBJ f, g;                                                                                         \
        SETTINGS s;                                                                                       \
        T q[4], rpy[3];                                                                                   \
        const T gyr0[3] = {0, 0, 0}, acc0[3] = {0, 0, (T)9.81}, mag0[3] = {0, 20, -40};                   \
        /* defaults and init */                                                                           \
        CHECK_EQ(att_##NAME##_##P##_default_settings(NULL), ATT_ERR_NULL);                                \
        CHECK_EQ(att_##NAME##_##P##_default_settings(&s), ATT_OK);                                        \
        CHECK(s.common.use_mag);                                                                          \
        CHECK_EQ(s.common.propagation, ATT_PROPAGATION_EXP);                                              \
        CHECK_EQ(att_##NAME##_##P##_init(NULL, &s), ATT_ERR_NULL);                                        \
        CHECK_EQ(att_##NAME##_##P##_init(&f, NULL), ATT_ERR_NULL);                                        \
        /* an object never initialized is refused by every function */                                    \
        memset(&f, 0, sizeof f);                                                                          \
        CHECK_EQ(att_##NAME##_##P##_update(&f, gyr0, acc0, NULL, (T)0.01), ATT_ERR_NOT_INITIALIZED);      \
        CHECK_EQ(att_##NAME##_##P##_get_quaternion(&f, q), ATT_ERR_NOT_INITIALIZED);                      \
        CHECK_EQ(att_##NAME##_##P##_get_euler(&f, rpy), ATT_ERR_NOT_INITIALIZED);                         \
        CHECK_EQ(att_##NAME##_##P##_set_quaternion(&f, q), ATT_ERR_NOT_INITIALIZED);                      \
        CHECK_EQ(att_##NAME##_##P##_reset(&f), ATT_ERR_NOT_INITIALIZED);                                  \
        /* out-of-range settings */                                                                       \
        SETTINGS bad = s;                                                                                 \
        bad.common.propagation = 99;                                                                      \
        CHECK_EQ(att_##NAME##_##P##_init(&f, &bad), ATT_ERR_PARAM);                                       \
        bad = s;                                                                                          \
        bad.common.limits.gyr_full_scale_rad_s = -1;                                                      \
        CHECK_EQ(att_##NAME##_##P##_init(&f, &bad), ATT_ERR_PARAM);                                       \
        bad = s;                                                                                          \
        bad.common.limits.acc_full_scale_m_s2 = (T)NAN;                                                   \
        CHECK_EQ(att_##NAME##_##P##_init(&f, &bad), ATT_ERR_PARAM);                                       \
        bad = s;                                                                                          \
        bad.common.recovery_time_s = -1;                                                                  \
        CHECK_EQ(att_##NAME##_##P##_init(&f, &bad), ATT_ERR_PARAM);                                       \
        bad = s;                                                                                          \
        bad.common.recovery_time_s = (T)NAN;                                                              \
        CHECK_EQ(att_##NAME##_##P##_init(&f, &bad), ATT_ERR_PARAM);                                       \
        CHECK_EQ(att_##NAME##_##P##_update(&f, gyr0, acc0, NULL, (T)0.01), ATT_ERR_NOT_INITIALIZED);      \
        /* a misaligned object */                                                                         \
        {                                                                                                 \
            static uint64_t raw[sizeof(OBJ) / 8 + 1];                                                     \
            OBJ *mis = (OBJ *)((char *)raw + 4);                                                          \
            CHECK_EQ(att_##NAME##_##P##_init(mis, &s), ATT_ERR_ALIGNMENT);                                \
        }                                                                                                 \
        /* an object of another type (an integrator) is refused */                                        \
        {                                                                                                 \
            static uint64_t other[(sizeof(OBJ) > sizeof(AttIntegratorF64) ? sizeof(OBJ)                   \
                                                                          : sizeof(AttIntegratorF64)) / 8]; \
            const double id[4] = {1, 0, 0, 0};                                                            \
            CHECK_EQ(att_integrator_f64_init((AttIntegratorF64 *)other, ATT_METHOD_EXP, 1, id), ATT_OK);  \
            CHECK_EQ(att_##NAME##_##P##_reset((OBJ *)other), ATT_ERR_NOT_INITIALIZED);                    \
        }                                                                                                 \
        CHECK_EQ(att_##NAME##_##P##_init(&f, &s), ATT_OK);                                                \
        /* update: gyro required, other sensors optional, bad dt rejected */                              \
        CHECK_EQ(att_##NAME##_##P##_update(NULL, gyr0, acc0, NULL, (T)0.01), ATT_ERR_NULL);               \
        CHECK_EQ(att_##NAME##_##P##_update(&f, NULL, acc0, NULL, (T)0.01), ATT_ERR_NULL);                 \
        int st = att_##NAME##_##P##_update(&f, gyr0, acc0, mag0, (T)0.01);                                \
        CHECK(st >= 0 && (st & ATT_STATUS_INITIALIZED) && (st & ATT_STATUS_ACC_USED));                    \
        st = att_##NAME##_##P##_update(&f, gyr0, NULL, NULL, (T)0.01);                                    \
        CHECK(st >= 0 && (st & ATT_STATUS_GYR_USED) && !(st & ATT_STATUS_ACC_USED));                      \
        st = att_##NAME##_##P##_update(&f, gyr0, acc0, mag0, (T)NAN);                                     \
        CHECK(st >= 0 && (st & ATT_STATUS_DT_INVALID));                                                   \
        {                                                                                                 \
            const T nan3[3] = {(T)NAN, 0, 0};                                                             \
            st = att_##NAME##_##P##_update(&f, gyr0, nan3, NULL, (T)0.01);                                \
            CHECK(st >= 0 && (st & ATT_STATUS_ACC_INVALID));                                              \
            st = att_##NAME##_##P##_update(&f, nan3, acc0, NULL, (T)0.01);                                \
            CHECK(st >= 0 && (st & ATT_STATUS_GYR_INVALID));                                              \
        }                                                                                                 \
        /* level and facing magnetic north: the identity */                                               \
        for (int k = 0; k < 500; k++) att_##NAME##_##P##_update(&f, gyr0, acc0, mag0, (T)0.01);           \
        CHECK_EQ(att_##NAME##_##P##_get_quaternion(&f, NULL), ATT_ERR_NULL);                              \
        CHECK_EQ(att_##NAME##_##P##_get_quaternion(&f, q), ATT_OK);                                       \
        CHECK(fabs(fabs((double)q[0]) - 1.0) < 1e-5);                                                     \
        /* set / get: a 90° yaw (the body x axis points north) */                                         \
        {                                                                                                 \
            const T qy[4] = {(T)2, 0, 0, (T)2}; /* normalized by the library */                           \
            const T zero[4] = {0, 0, 0, 0}, nanq[4] = {(T)NAN, 0, 0, 1};                                  \
            CHECK_EQ(att_##NAME##_##P##_set_quaternion(&f, NULL), ATT_ERR_NULL);                          \
            CHECK_EQ(att_##NAME##_##P##_set_quaternion(&f, zero), ATT_ERR_VALUE);                         \
            CHECK_EQ(att_##NAME##_##P##_set_quaternion(&f, nanq), ATT_ERR_VALUE);                         \
            CHECK_EQ(att_##NAME##_##P##_set_quaternion(&f, qy), ATT_OK);                                  \
            CHECK_EQ(att_##NAME##_##P##_get_quaternion(&f, q), ATT_OK);                                   \
            CHECK(fabs((double)q[0] - sqrt(0.5)) < 1e-6 && fabs((double)q[3] - sqrt(0.5)) < 1e-6);        \
            CHECK(fabs((double)q[1]) < 1e-6 && fabs((double)q[2]) < 1e-6);                                \
            CHECK_EQ(att_##NAME##_##P##_get_euler(&f, NULL), ATT_ERR_NULL);                               \
            CHECK_EQ(att_##NAME##_##P##_get_euler(&f, rpy), ATT_OK);                                      \
            CHECK(fabs((double)rpy[0]) < 1e-6 && fabs((double)rpy[1]) < 1e-6);                            \
            CHECK(fabs((double)rpy[2] - 1.5707963267948966) < 1e-6);                                                \
        }                                                                                                 \
        /* reset: back to uninitialized, the next accelerometer sample initializes */                     \
        CHECK_EQ(att_##NAME##_##P##_reset(NULL), ATT_ERR_NULL);                                           \
        CHECK_EQ(att_##NAME##_##P##_reset(&f), ATT_OK);                                                   \
        st = att_##NAME##_##P##_update(&f, gyr0, acc0, NULL, (T)0.01);                                    \
        CHECK(st >= 0 && (st & ATT_STATUS_INITIALIZED));                                                  \
        /* use_mag = false: a magnetometer sample is never used */                                        \
        {                                                                                                 \
            SETTINGS s6 = s;                                                                              \
            s6.common.use_mag = false;                                                                    \
            CHECK_EQ(att_##NAME##_##P##_init(&g, &s6), ATT_OK);                                           \
            int used = 0;                                                                                 \
            for (int k = 0; k < 200; k++)                                                                 \
                used |= att_##NAME##_##P##_update(&g, gyr0, acc0, mag0, (T)0.01) & ATT_STATUS_MAG_USED;   \
            CHECK_EQ(used, 0);                                                                            \
        }                                                                                                 \
        /* save half-way, continue; restore into a fresh object, continue: the same bits */               \
        {                                                                                                 \
            uint8_t buf[STATE_SIZE + 16], small[STATE_SIZE - 1];                                          \
            size_t written = 0, half = n / 2;                                                             \
            T qa[4], qb[4];                                                                               \
            T gyr[3], acc[3], mag[3];                                                                     \
            CHECK_EQ(att_##NAME##_##P##_init(&f, &s), ATT_OK);                                            \
            for (size_t k = 0; k < half; k++) {                                                           \
                SAMPLE_VEC(smp[k].gyr, gyr);                                                              \
                SAMPLE_VEC(smp[k].acc, acc);                                                              \
                SAMPLE_VEC(smp[k].mag, mag);                                                              \
                att_##NAME##_##P##_update(&f, gyr, smp[k].has_acc ? acc : NULL,                           \
                                          smp[k].has_mag ? mag : NULL, (T)smp[k].dt);                     \
            }                                                                                             \
            CHECK_EQ(att_##NAME##_##P##_save_state(NULL, buf, sizeof buf, &written), ATT_ERR_NULL);       \
            CHECK_EQ(att_##NAME##_##P##_save_state(&f, NULL, sizeof buf, &written), ATT_ERR_NULL);        \
            CHECK_EQ(att_##NAME##_##P##_save_state(&f, small, sizeof small, &written),                    \
                     ATT_ERR_BUFFER_TOO_SMALL);                                                           \
            CHECK_EQ(att_##NAME##_##P##_save_state(&f, buf, sizeof buf, NULL), ATT_OK);                   \
            CHECK_EQ(att_##NAME##_##P##_save_state(&f, buf, sizeof buf, &written), ATT_OK);               \
            CHECK_EQ(written, STATE_SIZE);                                                                \
            CHECK(memcmp(buf, "ATTS", 4) == 0);                                                           \
            CHECK_EQ(att_##NAME##_##P##_init(&g, &s), ATT_OK);                                            \
            /* damaged buffers are refused and leave the object as it was (the restore policy, */         \
            /* attitude::filter "Saving and restoring a state": a NaN in a saved state is refused) */    \
            CHECK_EQ(att_##NAME##_##P##_restore_state(&g, NULL, written), ATT_ERR_NULL);                  \
            CHECK_EQ(att_##NAME##_##P##_restore_state(&g, buf, written - 1), ATT_ERR_STATE);              \
            buf[4] ^= 0xff; /* format version */                                                          \
            CHECK_EQ(att_##NAME##_##P##_restore_state(&g, buf, written), ATT_ERR_STATE);                  \
            buf[4] ^= 0xff;                                                                               \
            {                                                                                             \
                uint8_t damaged[STATE_SIZE];                                                              \
                memcpy(damaged, buf, written);                                                            \
                memset(damaged + 8, 0xff, sizeof(T)); /* a NaN in the first quaternion component */       \
                CHECK_EQ(att_##NAME##_##P##_restore_state(&g, damaged, written), ATT_ERR_STATE);          \
            }                                                                                             \
            CHECK_EQ(att_##NAME##_##P##_get_quaternion(&g, q), ATT_OK);                                   \
            CHECK(q[0] == 1 && q[1] == 0 && q[2] == 0 && q[3] == 0);                                      \
            CHECK_EQ(att_##NAME##_##P##_restore_state(&g, buf, written), ATT_OK);                         \
            int same = 1;                                                                                 \
            for (size_t k = half; k < n; k++) {                                                           \
                SAMPLE_VEC(smp[k].gyr, gyr);                                                              \
                SAMPLE_VEC(smp[k].acc, acc);                                                              \
                SAMPLE_VEC(smp[k].mag, mag);                                                              \
                int sa = att_##NAME##_##P##_update(&f, gyr, smp[k].has_acc ? acc : NULL,                  \
                                                   smp[k].has_mag ? mag : NULL, (T)smp[k].dt);            \
                int sb = att_##NAME##_##P##_update(&g, gyr, smp[k].has_acc ? acc : NULL,                  \
                                                   smp[k].has_mag ? mag : NULL, (T)smp[k].dt);            \
                att_##NAME##_##P##_get_quaternion(&f, qa);                                                \
                att_##NAME##_##P##_get_quaternion(&g, qb);                                                \
                same &= sa == sb;                                                                         \
                for (int c = 0; c < 4; c++) same &= fabs((double)qa[c] - (double)qb[c]) <= RESTORE_TOL;    \
            }                                                                                             \
            CHECK(same);                                                                                  \
        }                                                                                                 \
    }                                                                                                     \
    static void NAME##_##P##_run(const Sample *smp, size_t n, const char *dir) {                         \
        char path[4096];                                                                                  \
        snprintf(path, sizeof path, "%s/%s_%s.txt", dir, #NAME, #P);                                      \
        FILE *out = fopen(path, "w");                                                                     \
        if (!out) {                                                                                       \
            perror(path);                                                                                 \
            exit(2);                                                                                      \
        }                                                                                                 \
        OBJ f;                                                                                            \
        SETTINGS s;                                                                                       \
        att_##NAME##_##P##_default_settings(&s);                                                          \
        CHECK_EQ(att_##NAME##_##P##_init(&f, &s), ATT_OK);                                                \
        T gyr[3], acc[3], mag[3], q[4];                                                                   \
        for (size_t k = 0; k < n; k++) {                                                                  \
            SAMPLE_VEC(smp[k].gyr, gyr);                                                                  \
            SAMPLE_VEC(smp[k].acc, acc);                                                                  \
            SAMPLE_VEC(smp[k].mag, mag);                                                                  \
            int st = att_##NAME##_##P##_update(&f, gyr, smp[k].has_acc ? acc : NULL,                      \
                                               smp[k].has_mag ? mag : NULL, (T)smp[k].dt);                \
            CHECK(st >= 0);                                                                               \
            att_##NAME##_##P##_get_quaternion(&f, q);                                                     \
            fprintf(out, "%d", st);                                                                       \
            for (int c = 0; c < 4; c++) fprintf(out, " " PRINT_BITS(q[c]));                               \
            fprintf(out, "\n");                                                                           \
        }                                                                                                 \
        fclose(out);                                                                                      \
    }

static void copy3(const double *in, double *out) { memcpy(out, in, 3 * sizeof *out); }

/* PRINT32(x) / PRINT64(x) expand to a printf format and its argument: the bits of x in hex. */
#define PRINT32(x) "%08" PRIx32, bits32(x)
#define PRINT64(x) "%016" PRIx64, bits64(x)

/* Restoring continues bit for bit for robust (RESTORE_TOL 0). Mahony's and Madgwick's Rust
 * set_state renormalizes the quaternion (common::try_unit_quat), which can move it by an ulp, so
 * their continuation is compared within a tolerance a few ulps wide. */
FILTER_TESTS(robust, AttRobustF32, AttRobustSettingsF32, float, f32, ATT_ROBUST_F32_STATE_SIZE, to_f32, PRINT32, 0)
FILTER_TESTS(robust, AttRobustF64, AttRobustSettingsF64, double, f64, ATT_ROBUST_F64_STATE_SIZE, copy3, PRINT64, 0)
FILTER_TESTS(mahony, AttMahonyF32, AttMahonySettingsF32, float, f32, ATT_MAHONY_F32_STATE_SIZE, to_f32, PRINT32, 1e-6)
FILTER_TESTS(mahony, AttMahonyF64, AttMahonySettingsF64, double, f64, ATT_MAHONY_F64_STATE_SIZE, copy3, PRINT64, 1e-14)
FILTER_TESTS(madgwick, AttMadgwickF32, AttMadgwickSettingsF32, float, f32, ATT_MADGWICK_F32_STATE_SIZE, to_f32, PRINT32, 1e-6)
FILTER_TESTS(madgwick, AttMadgwickF64, AttMadgwickSettingsF64, double, f64, ATT_MADGWICK_F64_STATE_SIZE, copy3, PRINT64, 1e-14)

/* The functions only some filters have. */
static void bias_checks(void) {
    AttRobustF32 r32;
    AttRobustF64 r64;
    AttRobustSettingsF32 rs32;
    AttRobustSettingsF64 rs64;
    AttMahonyF32 m32;
    AttMahonyF64 m64;
    AttMahonySettingsF32 ms32;
    AttMahonySettingsF64 ms64;
    float b32[3], s32[3];
    double b64[3], s64[3];
    /* a gyro bias of (0.01, -0.02, 0.005) rad/s at rest: every estimate converges to it */
    const float g32[3] = {0.01f, -0.02f, 0.005f}, a32[3] = {0, 0, 9.81f};
    const double g64[3] = {0.01, -0.02, 0.005}, a64[3] = {0, 0, 9.81};
    att_robust_f32_default_settings(&rs32);
    att_robust_f64_default_settings(&rs64);
    att_mahony_f32_default_settings(&ms32);
    att_mahony_f64_default_settings(&ms64);
    CHECK_EQ(att_robust_f32_init(&r32, &rs32), ATT_OK);
    CHECK_EQ(att_robust_f64_init(&r64, &rs64), ATT_OK);
    CHECK_EQ(att_mahony_f32_init(&m32, &ms32), ATT_OK);
    CHECK_EQ(att_mahony_f64_init(&m64, &ms64), ATT_OK);
    CHECK_EQ(att_robust_f32_get_bias_std(&r32, s32), ATT_OK);
    CHECK_EQ(att_robust_f64_get_bias_std(&r64, s64), ATT_OK);
    const double s0 = s64[0];
    CHECK(s0 > 0 && fabs(s32[0] - s0) < 1e-6);
    for (int k = 0; k < 120 * 100; k++) {
        att_robust_f32_update(&r32, g32, a32, NULL, 0.01f);
        att_robust_f64_update(&r64, g64, a64, NULL, 0.01);
        att_mahony_f32_update(&m32, g32, a32, NULL, 0.01f);
        att_mahony_f64_update(&m64, g64, a64, NULL, 0.01);
    }
    CHECK_EQ(att_robust_f32_get_bias(NULL, b32), ATT_ERR_NULL);
    CHECK_EQ(att_robust_f32_get_bias(&r32, NULL), ATT_ERR_NULL);
    CHECK_EQ(att_robust_f32_get_bias(&r32, b32), ATT_OK);
    CHECK_EQ(att_robust_f64_get_bias(&r64, b64), ATT_OK);
    for (int k = 0; k < 3; k++) {
        CHECK(fabs(b32[k] - g32[k]) < 1e-3);
        CHECK(fabs(b64[k] - g64[k]) < 1e-3);
    }
    CHECK_EQ(att_robust_f32_get_bias_std(NULL, s32), ATT_ERR_NULL);
    CHECK_EQ(att_robust_f32_get_bias_std(&r32, s32), ATT_OK);
    CHECK_EQ(att_robust_f64_get_bias_std(&r64, s64), ATT_OK);
    for (int k = 0; k < 3; k++) CHECK(s64[k] > 0 && s64[k] < s0 && s32[k] > 0 && s32[k] < s0);
    CHECK_EQ(att_mahony_f32_get_bias(NULL, b32), ATT_ERR_NULL);
    CHECK_EQ(att_mahony_f32_get_bias(&m32, b32), ATT_OK);
    CHECK_EQ(att_mahony_f64_get_bias(&m64, b64), ATT_OK);
    /* the x and y components are observable from gravity; z (about gravity) is not in 6D */
    for (int k = 0; k < 2; k++) {
        CHECK(fabs(b32[k] - g32[k]) < 1e-3);
        CHECK(fabs(b64[k] - g64[k]) < 1e-3);
    }
    /* wrong types are refused */
    CHECK_EQ(att_robust_f32_get_bias((const AttRobustF32 *)(const void *)&r64, b32),
             ATT_ERR_NOT_INITIALIZED);
}

/* The robust filter's 1σ of inclination and heading (att_robust_*_get_sigma, radians). */
#define SIGMA_CHECKS(p, P, T)                                                                           \
    static void sigma_##p##_checks(void) {                                                        \
        AttRobust##P f6, f9;                                                                      \
        AttRobustSettings##P s;                                                                   \
        T tilt = -1, heading = -1;                                                                \
        const T gyr[3] = {(T)0.2, (T)-0.1, (T)0.3}, acc[3] = {0, 0, (T)9.81};                     \
        const T mag[3] = {0, 20, -40};                                                            \
        CHECK_EQ(att_robust_##p##_default_settings(&s), ATT_OK);                                  \
        CHECK(s.acc_gate);                                                                        \
        memset(&f6, 0, sizeof f6);                                                                \
        CHECK_EQ(att_robust_##p##_get_sigma(&f6, &tilt, &heading), ATT_ERR_NOT_INITIALIZED);      \
        CHECK_EQ(att_robust_##p##_init(&f6, &s), ATT_OK);                                         \
        CHECK_EQ(att_robust_##p##_init(&f9, &s), ATT_OK);                                         \
        /* NULL anywhere: an error and nothing written */                                         \
        CHECK_EQ(att_robust_##p##_get_sigma(NULL, &tilt, &heading), ATT_ERR_NULL);                \
        CHECK_EQ(att_robust_##p##_get_sigma(&f6, NULL, &heading), ATT_ERR_NULL);                  \
        CHECK_EQ(att_robust_##p##_get_sigma(&f6, &tilt, NULL), ATT_ERR_NULL);                     \
        CHECK(tilt == -1 && heading == -1);                                                       \
        {                                                                                         \
            /* an object of another type is refused */                                            \
            AttMahony##P m;                                                                       \
            AttMahonySettings##P ms;                                                              \
            att_mahony_##p##_default_settings(&ms);                                               \
            CHECK_EQ(att_mahony_##p##_init(&m, &ms), ATT_OK);                                     \
            CHECK_EQ(att_robust_##p##_get_sigma((const AttRobust##P *)(const void *)&m, &tilt,    \
                                                &heading),                                        \
                     ATT_ERR_NOT_INITIALIZED);                                                    \
        }                                                                                         \
        /* rotating about a tilted axis at 100 Hz: 6D (no magnetometer) and 9D */                 \
        T h6_10 = 0, h6_60 = 0, h9_60 = 0, t6_60 = 0;                                             \
        for (int k = 1; k <= 6000; k++) {                                                         \
            att_robust_##p##_update(&f6, gyr, acc, NULL, (T)0.01);                                \
            att_robust_##p##_update(&f9, gyr, acc, mag, (T)0.01);                                 \
            if (k == 1000) CHECK_EQ(att_robust_##p##_get_sigma(&f6, &tilt, &h6_10), ATT_OK);      \
        }                                                                                         \
        CHECK_EQ(att_robust_##p##_get_sigma(&f6, &t6_60, &h6_60), ATT_OK);                        \
        CHECK_EQ(att_robust_##p##_get_sigma(&f9, &tilt, &h9_60), ATT_OK);                         \
        CHECK(isfinite((double)t6_60) && t6_60 > 0);                                              \
        /* without a magnetometer the heading σ grows with time; with one it stays bounded */     \
        CHECK(isfinite((double)h6_60) && h6_60 > h6_10 && h6_10 > 0);                             \
        CHECK(isfinite((double)h9_60) && h9_60 > 0 && h9_60 < h6_60);                             \
    }                                                                                             \
    /* OUT_DIR/robust_sigma_<p>.txt: per row the bits of sigma_tilt_rad and sigma_heading_rad */  \
    static void sigma_##p##_run(const Sample *smp, size_t n, const char *dir, void (*vec)(const double *, T *)) { \
        char path[4096];                                                                          \
        snprintf(path, sizeof path, "%s/robust_sigma_%s.txt", dir, #p);                           \
        FILE *out = fopen(path, "w");                                                             \
        if (!out) {                                                                               \
            perror(path);                                                                         \
            exit(2);                                                                              \
        }                                                                                         \
        AttRobust##P f;                                                                           \
        AttRobustSettings##P s;                                                                   \
        att_robust_##p##_default_settings(&s);                                                    \
        CHECK_EQ(att_robust_##p##_init(&f, &s), ATT_OK);                                          \
        T gyr[3], acc[3], mag[3], tilt, heading;                                                  \
        for (size_t k = 0; k < n; k++) {                                                          \
            vec(smp[k].gyr, gyr);                                                                 \
            vec(smp[k].acc, acc);                                                                 \
            vec(smp[k].mag, mag);                                                                 \
            att_robust_##p##_update(&f, gyr, smp[k].has_acc ? acc : NULL,                         \
                                    smp[k].has_mag ? mag : NULL, (T)smp[k].dt);                   \
            CHECK_EQ(att_robust_##p##_get_sigma(&f, &tilt, &heading), ATT_OK);                    \
            fprintf(out, SIGMA_BITS_##p(tilt));                                                   \
            fprintf(out, " " SIGMA_BITS_##p(heading));                                            \
            fprintf(out, "\n");                                                                   \
        }                                                                                         \
        fclose(out);                                                                              \
    }

#define SIGMA_BITS_f32(x) PRINT32(x)
#define SIGMA_BITS_f64(x) PRINT64(x)
SIGMA_CHECKS(f32, F32, float)
SIGMA_CHECKS(f64, F64, double)

/* The attitude-update methods: a constant 1 rad/s about z for 1 s turns by 1 rad exactly (up to
 * each method's truncation error, O(dθ³) per step, below 1e-4 rad after 100 steps of 0.01 rad). */
#define INTEGRATOR_CHECKS(p, P, T, TOL)                                                               \
    static void integrator_##p##_checks(void) {                                                    \
        AttIntegrator##P it;                                                                       \
        const T id[4] = {1, 0, 0, 0}, zero[4] = {0, 0, 0, 0};                                      \
        T q[4];                                                                                    \
        const unsigned methods[][2] = {                                                            \
            {ATT_METHOD_RK1_NORMALIZED, 1}, {ATT_METHOD_RK2, 1}, {ATT_METHOD_RK4, 1},              \
            {ATT_METHOD_EXP, 1}, {ATT_METHOD_EULER_ANGLES, 1}, {ATT_METHOD_DCM, 1},                \
            {ATT_METHOD_ROTVEC_OPTIMAL, 1}, {ATT_METHOD_ROTVEC_OPTIMAL, 2},                        \
            {ATT_METHOD_ROTVEC_OPTIMAL, 3}, {ATT_METHOD_ROTVEC_POLY, 3},                           \
            {ATT_METHOD_ROTVEC_OPTIMAL, 4}, {ATT_METHOD_ROTVEC_POLY, 4}};                          \
        CHECK_EQ(att_integrator_##p##_init(NULL, ATT_METHOD_EXP, 1, id), ATT_ERR_NULL);            \
        CHECK_EQ(att_integrator_##p##_init(&it, ATT_METHOD_EXP, 1, NULL), ATT_ERR_NULL);           \
        CHECK_EQ(att_integrator_##p##_init(&it, ATT_METHOD_EXP, 1, zero), ATT_ERR_VALUE);          \
        CHECK_EQ(att_integrator_##p##_init(&it, 99, 1, id), ATT_ERR_PARAM);                        \
        CHECK_EQ(att_integrator_##p##_init(&it, ATT_METHOD_ROTVEC_OPTIMAL, 5, id), ATT_ERR_PARAM); \
        CHECK_EQ(att_integrator_##p##_init(&it, ATT_METHOD_ROTVEC_POLY, 2, id), ATT_ERR_PARAM);    \
        for (size_t m = 0; m < sizeof methods / sizeof methods[0]; m++) {                          \
            CHECK_EQ(att_integrator_##p##_init(&it, methods[m][0], methods[m][1], id), ATT_OK);    \
            int per = att_integrator_##p##_intervals_per_update(&it);                              \
            CHECK(per >= 1 && per <= 4);                                                           \
            AttGyroInterval##P iv[4];                                                              \
            for (int k = 0; k < 4; k++) {                                                          \
                iv[k].dt_s = (T)0.01;                                                              \
                iv[k].w_start_rad_s[0] = iv[k].w_start_rad_s[1] = 0;                               \
                iv[k].w_end_rad_s[0] = iv[k].w_end_rad_s[1] = 0;                                   \
                iv[k].w_start_rad_s[2] = iv[k].w_end_rad_s[2] = 1;                                 \
                iv[k].has_dtheta = false;                                                          \
            }                                                                                      \
            CHECK_EQ(att_integrator_##p##_update(&it, iv, (size_t)per + 1), ATT_ERR_UPDATE);       \
            CHECK_EQ(att_integrator_##p##_update(&it, NULL, (size_t)per), ATT_ERR_NULL);           \
            for (int k = 0; k < 100 / per; k++)                                                    \
                CHECK_EQ(att_integrator_##p##_update(&it, iv, (size_t)per), ATT_OK);               \
            CHECK_EQ(att_integrator_##p##_get_quaternion(&it, q), ATT_OK);                         \
            double angle = 2 * atan2(sqrt((double)(q[1] * q[1] + q[2] * q[2] + q[3] * q[3])),      \
                                     (double)q[0]);                                                \
            double turned = (double)(100 / per * per) * 0.01;                                      \
            if (fabs(angle - turned) > TOL)                                                        \
                fprintf(stderr, "method %u:%u angle %.9g expected %.9g\n", methods[m][0],          \
                        methods[m][1], angle, turned);                                             \
            CHECK(fabs(angle - turned) <= TOL && q[3] > 0);                                        \
            iv[0].dt_s = (T)NAN;                                                                   \
            CHECK_EQ(att_integrator_##p##_update(&it, iv, (size_t)per), ATT_ERR_UPDATE);           \
        }                                                                                          \
        CHECK_EQ(att_integrator_##p##_set_quaternion(&it, zero), ATT_ERR_VALUE);                   \
        CHECK_EQ(att_integrator_##p##_set_quaternion(&it, id), ATT_OK);                            \
        CHECK_EQ(att_integrator_##p##_get_quaternion(&it, q), ATT_OK);                             \
        CHECK(q[0] == 1 && q[3] == 0);                                                             \
        CHECK_EQ(att_integrator_##p##_get_quaternion(NULL, q), ATT_ERR_NULL);                      \
        CHECK_EQ(att_integrator_##p##_intervals_per_update(NULL), ATT_ERR_NULL);                   \
    }

INTEGRATOR_CHECKS(f32, F32, float, 1e-4)
INTEGRATOR_CHECKS(f64, F64, double, 1e-4)

/* Mountings: a name and quarter-turn angles give the same exact alignment, applied as signed
 * copies; other angles a rotation; bad text and NULL are error codes. */
static void mounting_checks(void) {
    AttMounting m, a;
    const double v[3] = {1.5, -2.25, 3.125};
    double w[3];
    float vf[3] = {1.5f, -2.25f, 3.125f}, wf[3];
    CHECK_EQ(att_mounting_parse("+Y-X+Z", &m), ATT_OK);
    CHECK_EQ(m.aligned, 1);
    CHECK_EQ(att_mounting_apply_f64(&m, v, w), ATT_OK);
    CHECK(w[0] == v[1] && w[1] == -v[0] && w[2] == v[2]);
    CHECK_EQ(att_mounting_apply_f32(&m, vf, wf), ATT_OK);
    CHECK(wf[0] == vf[1] && wf[1] == -vf[0] && wf[2] == vf[2]);
    /* in place */
    copy3(v, w);
    CHECK_EQ(att_mounting_apply_f64(&m, w, w), ATT_OK);
    CHECK(w[0] == v[1] && w[1] == -v[0] && w[2] == v[2]);
    CHECK_EQ(att_mounting_parse("0,0,90", &a), ATT_OK);
    CHECK_EQ(a.aligned, 1);
    CHECK_EQ(att_mounting_parse("-Y+X+Z", &m), ATT_OK);
    CHECK(memcmp(a.axis, m.axis, 3) == 0 && memcmp(a.negative, m.negative, 3) == 0);
    CHECK_EQ(att_mounting_parse(" 0, 0, 10 ", &a), ATT_OK);
    CHECK_EQ(a.aligned, 0);
    CHECK_EQ(att_mounting_apply_f64(&a, v, w), ATT_OK);
    CHECK(fabs(w[0] - (cos(10 * 3.14159265358979323846 / 180) * v[0] - sin(10 * 3.14159265358979323846 / 180) * v[1])) < 1e-15);
    CHECK(fabs(w[2] - v[2]) < 1e-15);
    CHECK_EQ(att_mounting_parse("+X+Y-Z", &m), ATT_ERR_MOUNTING);
    CHECK_EQ(att_mounting_parse("+X+X+Z", &m), ATT_ERR_MOUNTING);
    CHECK_EQ(att_mounting_parse("0,0", &m), ATT_ERR_MOUNTING);
    CHECK_EQ(att_mounting_parse("nan,0,0", &m), ATT_ERR_MOUNTING);
    CHECK_EQ(att_mounting_parse(NULL, &m), ATT_ERR_NULL);
    CHECK_EQ(att_mounting_parse("+X+Y+Z", NULL), ATT_ERR_NULL);
    CHECK_EQ(att_mounting_apply_f64(NULL, v, w), ATT_ERR_NULL);
    CHECK_EQ(att_mounting_apply_f64(&m, NULL, w), ATT_ERR_NULL);
    /* a hand-made alignment that is not one of the 24 (a mirror) is refused */
    CHECK_EQ(att_mounting_parse("+X+Y+Z", &m), ATT_OK);
    m.negative[2] = 1;
    CHECK_EQ(att_mounting_apply_f64(&m, v, w), ATT_ERR_VALUE);
    m.negative[2] = 0;
    m.axis[2] = 7;
    CHECK_EQ(att_mounting_apply_f64(&m, v, w), ATT_ERR_VALUE);
}

/*
 * GNSS aiding (att_aiding_f32_*, att_robust_f32_update_aided), as firmware feeds it: a level
 * coordinated turn in closed form at 20 m/s, bank phi = atan(v*rate/g) = 22.2 deg at 0.2 rad/s,
 * rolled in over 20-22 s (coordinated throughout: yaw rate -g*tan(roll)/v), held to 80 s.
 * Attitude q = Rz(psi)*Rx(roll); body rate (roll', psi'*sin(roll), psi'*cos(roll)); specific
 * force along body z, g/cos(roll); field (0, 20, -40) uT turned into the body; GNSS velocity
 * v*(cos psi, sin psi, 0) at 10 Hz, pushed 0.1 s after its time of validity with age 0.1 s. The
 * accelerometer sees no horizontal force in the turn, so an unaided filter drifts towards level
 * by the bank; aided, the inclination error stays small. Returns the worst inclination error
 * over 40-80 s, rad.
 */
#define ATT_TEST_PI 3.14159265358979323846

static double aided_turn(int with_gnss) {
    AttRobustF32 f;
    AttRobustSettingsF32 rs;
    AttAidingF32 aid;
    const double dt = 0.01, v = 20.0, g = 9.81, rate = 0.2;
    const double phi = atan(v * rate / g);
    double psi = ATT_TEST_PI / 2, roll = 0.0, worst = 0.0;
    double vel_hist[11][3] = {{0}};
    att_robust_f32_default_settings(&rs);
    CHECK_EQ(att_robust_f32_init(&f, &rs), ATT_OK);
    CHECK_EQ(att_aiding_f32_init(&aid, 0.0f), ATT_OK);
    for (int k = 0; k < 8000; k++) {
        const double t = k * dt;
        const double roll_next = t < 20.0 ? 0.0 : (t < 22.0 ? -phi * (t - 20.0) / 2.0 : -phi);
        const double roll_rate = (roll_next - roll) / dt;
        const double psi_rate = -g * tan(roll) / v;
        const double sr = sin(roll), cr = cos(roll), sp = sin(psi), cp = cos(psi);
        const float gyr[3] = {(float)roll_rate, (float)(psi_rate * sr), (float)(psi_rate * cr)};
        const float acc[3] = {0.0f, 0.0f, (float)(g / cr)};
        /* m_body = Rx(roll)^T Rz(psi)^T m_nav, m_nav = (0, 20, -40) */
        const double ux = sp * 20.0, uy = cp * 20.0, uz = -40.0;
        const float mag[3] = {(float)ux, (float)(cr * uy + sr * uz), (float)(-sr * uy + cr * uz)};
        int aid_st = 0;
        const int st = att_robust_f32_update_aided(&f, &aid, gyr, acc, mag, (float)dt, &aid_st);
        CHECK(st >= 0);
        /* this sample's velocity; the one of 0.1 s ago arrives now */
        memmove(vel_hist[1], vel_hist[0], 10 * sizeof vel_hist[0]);
        vel_hist[0][0] = v * cp;
        vel_hist[0][1] = v * sp;
        vel_hist[0][2] = 0.0;
        if (with_gnss && k >= 10 && (k - 10) % 10 == 0) {
            const float vel[3] = {(float)vel_hist[10][0], (float)vel_hist[10][1], 0.0f};
            CHECK_EQ(att_aiding_f32_push_gnss(&aid, 0.1f, vel, 0.1f), ATT_OK);
        }
        if (t >= 40.0) {
            float q[4];
            att_robust_f32_get_quaternion(&f, q);
            /* the estimated and the true up vector in the body: row 3 of R(q), and (0, sr, cr) */
            const double ex = 2.0 * (q[1] * q[3] - q[0] * q[2]);
            const double ey = 2.0 * (q[2] * q[3] + q[0] * q[1]);
            const double ez = 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]);
            const double n = sqrt(ex * ex + ey * ey + ez * ez);
            const double c = (ey * sin(roll_next) + ez * cos(roll_next)) / n;
            const double e = acos(c > 1.0 ? 1.0 : c);
            if (e > worst) worst = e;
            if (with_gnss) CHECK(aid_st & ATT_AID_GNSS_USED);
        }
        psi += psi_rate * dt;
        roll = roll_next;
    }
    return worst;
}

static void aiding_checks(void) {
    const double without = aided_turn(0), with = aided_turn(1);
    printf("C aiding: worst inclination error in the turn %.2f deg without GNSS, %.2f deg with\n",
           without * 180.0 / ATT_TEST_PI, with * 180.0 / ATT_TEST_PI);
    CHECK(without * 180.0 / ATT_TEST_PI > 10.0);
    CHECK(with * 180.0 / ATT_TEST_PI < 2.0 && with < without / 5.0);
    /* bad arguments */
    AttAidingF32 aid;
    const float v[3] = {1, 2, 0};
    CHECK_EQ(att_aiding_f32_init(NULL, 0.0f), ATT_ERR_NULL);
    CHECK_EQ(att_aiding_f32_init(&aid, NAN), ATT_ERR_PARAM);
    CHECK_EQ(att_aiding_f32_init(&aid, 0.05f), ATT_OK);
    CHECK_EQ(att_aiding_f32_push_gnss(&aid, -1.0f, v, 0.1f), ATT_ERR_VALUE);
    CHECK_EQ(att_aiding_f32_push_gnss(&aid, 0.1f, NULL, 0.1f), ATT_ERR_NULL);
    CHECK_EQ(att_aiding_f32_push_airspeed(&aid, 0.0f, -3.0f), ATT_ERR_VALUE);
    CHECK_EQ(att_aiding_f32_push_airspeed(&aid, 0.0f, 20.0f), ATT_OK);
    CHECK_EQ(att_aiding_f32_reset(&aid), ATT_OK);
    /* an object of another type is not an aiding object */
    AttRobustF32 r;
    AttRobustSettingsF32 rs;
    att_robust_f32_default_settings(&rs);
    CHECK_EQ(att_robust_f32_init(&r, &rs), ATT_OK);
    CHECK_EQ(att_aiding_f32_reset((AttAidingF32 *)(void *)&r), ATT_ERR_NOT_INITIALIZED);
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: %s SAMPLES.txt OUT_DIR\n", argv[0]);
        return 2;
    }
    size_t n = 0;
    Sample *smp = read_samples(argv[1], &n);
    if (n < 10) {
        fprintf(stderr, "%s: only %zu samples\n", argv[1], n);
        return 2;
    }
    robust_f32_check(smp, n);
    robust_f64_check(smp, n);
    mahony_f32_check(smp, n);
    mahony_f64_check(smp, n);
    madgwick_f32_check(smp, n);
    madgwick_f64_check(smp, n);
    bias_checks();
    sigma_f32_checks();
    sigma_f64_checks();
    integrator_f32_checks();
    integrator_f64_checks();
    mounting_checks();
    aiding_checks();
    robust_f32_run(smp, n, argv[2]);
    robust_f64_run(smp, n, argv[2]);
    mahony_f32_run(smp, n, argv[2]);
    mahony_f64_run(smp, n, argv[2]);
    madgwick_f32_run(smp, n, argv[2]);
    madgwick_f64_run(smp, n, argv[2]);
    sigma_f32_run(smp, n, argv[2], to_f32);
    sigma_f64_run(smp, n, argv[2], copy3);
    free(smp);
    printf("C API: %d checks, %d failed\n", checks, failures);
    return failures == 0 ? 0 : 1;
}
