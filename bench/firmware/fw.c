/*
 * The firmware of bench/firmware.sh, one filter per image (-DFILTER=1 robust, 2 mahony,
 * 3 madgwick, 4 Fusion's AHRS; 0 none, the baseline), all in float.
 *
 *   default      the minimal image for the flash figure: init, then forever update (6D or 9D, as
 *                a volatile flag says) and read the quaternion; sensor data from volatile memory,
 *                no output, nothing else linked in.
 *   -DSEMIHOSTING the measurement image for QEMU (mps2-an386, -icount shift=0): 2000 generated
 *                samples at 100 Hz through the filter in 6D and in 9D; prints the quaternion bits
 *                every 100 samples and the instructions per update (SysTick under -icount).
 *   -DHOST       the same measurement program on the host (quaternion lines only), to compare
 *                the target's results with the host's float build.
 *
 * The samples are generated with + - * / and sqrtf only (IEEE-exact on both machines, compiled
 * with -ffp-contract=off), so target and host filters see bit-identical inputs.
 */
#include <stdint.h>

#if FILTER == 4
#include "Fusion.h"
#else
#include "attitude.h"
#endif

typedef struct {
    float gyr[3], acc[3], mag[3];
} Sample;

/* ---- the filter behind one interface ---- */
#if FILTER == 1
static AttRobustF32 f;
static void filter_init(void) {
    AttRobustSettingsF32 s;
    att_robust_f32_default_settings(&s);
    att_robust_f32_init(&f, &s);
}
static void filter_update(const Sample *x, int use_mag) {
    att_robust_f32_update(&f, x->gyr, x->acc, use_mag ? x->mag : 0, 0.01f);
}
static void filter_quat(float q[4]) { att_robust_f32_get_quaternion(&f, q); }
#elif FILTER == 2
static AttMahonyF32 f;
static void filter_init(void) {
    AttMahonySettingsF32 s;
    att_mahony_f32_default_settings(&s);
    att_mahony_f32_init(&f, &s);
}
static void filter_update(const Sample *x, int use_mag) {
    att_mahony_f32_update(&f, x->gyr, x->acc, use_mag ? x->mag : 0, 0.01f);
}
static void filter_quat(float q[4]) { att_mahony_f32_get_quaternion(&f, q); }
#elif FILTER == 3
static AttMadgwickF32 f;
static void filter_init(void) {
    AttMadgwickSettingsF32 s;
    att_madgwick_f32_default_settings(&s);
    att_madgwick_f32_init(&f, &s);
}
static void filter_update(const Sample *x, int use_mag) {
    att_madgwick_f32_update(&f, x->gyr, x->acc, use_mag ? x->mag : 0, 0.01f);
}
static void filter_quat(float q[4]) { att_madgwick_f32_get_quaternion(&f, q); }
#elif FILTER == 4
static FusionAhrs f;
static void filter_init(void) {
    FusionAhrsInitialise(&f);
    FusionAhrsSettings s = fusionAhrsDefaultSettings;
    s.sampleRate = 100.0f;
    FusionAhrsSetSettings(&f, &s);
}
static void filter_update(const Sample *x, int use_mag) {
    /* Fusion takes deg/s and g */
    const FusionVector g = {{x->gyr[0] * 57.29578f, x->gyr[1] * 57.29578f, x->gyr[2] * 57.29578f}};
    const FusionVector a = {{x->acc[0] / 9.81f, x->acc[1] / 9.81f, x->acc[2] / 9.81f}};
    if (use_mag) {
        const FusionVector m = {{x->mag[0], x->mag[1], x->mag[2]}};
        FusionAhrsUpdate(&f, g, a, m);
    } else {
        FusionAhrsUpdateNoMagnetometer(&f, g, a);
    }
}
static void filter_quat(float q[4]) {
    const FusionQuaternion r = FusionAhrsGetQuaternion(&f);
    for (int k = 0; k < 4; k++) q[k] = r.array[k];
}
#elif FILTER == 0
/* no filter: the start-up, the loop and the volatile I/O alone (the baseline image) */
static volatile float f[4];
static void filter_init(void) {}
static void filter_update(const Sample *x, int use_mag) { f[0] = x->gyr[0] + (float)use_mag; }
static void filter_quat(float q[4]) {
    for (int k = 0; k < 4; k++) q[k] = f[k];
}
#else
#error "FILTER must be 0 (none), 1 (robust), 2 (mahony), 3 (madgwick) or 4 (Fusion)"
#endif

#if !defined(SEMIHOSTING) && !defined(HOST)

/* ---- the minimal image: only the filter ---- */
volatile Sample sensor_in;
volatile int sensor_has_mag;
volatile float attitude_out[4];

int main(void) {
    filter_init();
    for (;;) {
        Sample s;
        for (int k = 0; k < 3; k++) {
            s.gyr[k] = sensor_in.gyr[k];
            s.acc[k] = sensor_in.acc[k];
            s.mag[k] = sensor_in.mag[k];
        }
        float q[4];
        filter_update(&s, sensor_has_mag);
        filter_quat(q);
        for (int k = 0; k < 4; k++) attitude_out[k] = q[k];
    }
}

#else

/* ---- the measurement program ---- */
#include <math.h>
#include <string.h>

#define N 2000

static uint32_t lcg = 12345u;
static float noise(void) { /* uniform in [-0.5, 0.5), exactly representable steps */
    lcg = lcg * 1664525u + 1013904223u;
    return (float)(lcg >> 8) / 16777216.0f - 0.5f;
}

static Sample samples[N];

/* A tumbling motion integrated in float: body rate (0.5 sin, 0.3 cos, 0.2) rad/s from a rotating
 * 2-vector, RK1 quaternion steps with normalization; gravity and a field (0, 20, -40) in the body
 * frame from the quaternion; a gyro bias and noise. */
static void generate(void) {
    float q[4] = {1, 0, 0, 0}, sx = 0, cx = 1;
    const float cs = 0.99995f, sn = 0.0099998333f, dt = 0.01f;
    for (int k = 0; k < N; k++) {
        const float w[3] = {0.5f * sx, 0.3f * cx, 0.2f};
        const float nx = cx * cs - sx * sn, ny = sx * cs + cx * sn;
        cx = nx;
        sx = ny;
        const float qw = q[0], qx = q[1], qy = q[2], qz = q[3], h = 0.5f * dt;
        q[0] = qw + h * (-qx * w[0] - qy * w[1] - qz * w[2]);
        q[1] = qx + h * (qw * w[0] + qy * w[2] - qz * w[1]);
        q[2] = qy + h * (qw * w[1] - qx * w[2] + qz * w[0]);
        q[3] = qz + h * (qw * w[2] + qx * w[1] - qy * w[0]);
        const float n = sqrtf(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        for (int c = 0; c < 4; c++) q[c] = q[c] / n;
        /* R^T v for v = (0, vy, vz): the body-frame view of a navigation vector */
        const float a = q[0], b = q[1], c = q[2], d = q[3];
        const float r01 = 2 * (b * c + a * d), r02 = 2 * (b * d - a * c);
        const float r11 = a * a - b * b + c * c - d * d, r12 = 2 * (c * d + a * b);
        const float r21 = 2 * (c * d - a * b), r22 = a * a - b * b - c * c + d * d;
        const float g[3] = {r02 * 9.81f, r12 * 9.81f, r22 * 9.81f};
        const float m[3] = {r01 * 20.0f - r02 * 40.0f, r11 * 20.0f - r12 * 40.0f, r21 * 20.0f - r22 * 40.0f};
        const float bias[3] = {0.01f, -0.02f, 0.005f};
        for (int c2 = 0; c2 < 3; c2++) {
            samples[k].gyr[c2] = w[c2] + bias[c2] + 0.004f * noise();
            samples[k].acc[c2] = g[c2] + 0.1f * noise();
            samples[k].mag[c2] = m[c2] + 0.5f * noise();
        }
    }
}

#ifdef HOST
#include <stdio.h>
static void out(const char *s) { fputs(s, stdout); }
#else
void sh_write(const char *s);
static void out(const char *s) { sh_write(s); }
#endif

static void out_hex(uint32_t v) {
    char b[10];
    for (int k = 0; k < 8; k++) b[k] = "0123456789abcdef"[(v >> (28 - 4 * k)) & 15];
    b[8] = ' ';
    b[9] = 0;
    out(b);
}

static void out_dec(uint32_t v) {
    char b[12];
    int n = 11;
    b[n] = 0;
    do {
        b[--n] = (char)('0' + v % 10);
        v /= 10;
    } while (v);
    out(b + n);
}

#ifndef HOST
#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
static uint32_t ticks(uint32_t from, uint32_t to) { return (from - to) & 0xFFFFFFu; } /* counts down */
__attribute__((noinline)) static void empty_update(const Sample *x, int use_mag) {
    __asm__ volatile("" : : "r"(x), "r"(use_mag) : "memory");
}
/* A loop of exactly 2 instructions per iteration (subs, bne), to calibrate ticks → instructions. */
__attribute__((noinline)) static void known_loop(uint32_t n) {
    __asm__ volatile("1: subs %0, %0, #1\n bne 1b" : "+r"(n) : : "cc");
}
#endif

int main(void) {
    generate();
#ifndef HOST
    SYST_RVR = 0xFFFFFFu;
    SYST_CVR = 0;
    SYST_CSR = 5u; /* enable, processor clock */
    uint32_t t0 = SYST_CVR;
    known_loop(100000u);
    uint32_t t1 = SYST_CVR;
    const uint32_t calib_ticks = ticks(t0, t1);
    out("calibration: 200000 instructions = ");
    out_dec(calib_ticks);
    out(" ticks\n");
#endif
    for (int use_mag = 0; use_mag < 2; use_mag++) {
        filter_init();
#ifndef HOST
        /* the loop's own cost, with an empty function in place of the filter */
        uint32_t e0 = SYST_CVR;
        for (int k = 0; k < N; k++) empty_update(&samples[k], use_mag);
        uint32_t e1 = SYST_CVR;
        uint32_t u0 = SYST_CVR;
        for (int k = 0; k < N; k++) filter_update(&samples[k], use_mag);
        uint32_t u1 = SYST_CVR;
        /* instructions = ticks · (200000 / calib_ticks); per update, the empty loop subtracted */
        const uint64_t net = (uint64_t)(ticks(u0, u1) - ticks(e0, e1)) * 200000u / calib_ticks;
        out(use_mag ? "9d" : "6d");
        out(" instructions per update: ");
        out_dec((uint32_t)(net / N));
        out("\n");
        filter_init();
#endif
        for (int k = 0; k < N; k++) {
            float q[4];
            filter_update(&samples[k], use_mag);
            if (k % 100 == 99) {
                filter_quat(q);
                out(use_mag ? "q9d " : "q6d ");
                out_dec((uint32_t)k);
                out(" ");
                for (int c = 0; c < 4; c++) {
                    uint32_t b;
                    memcpy(&b, &q[c], 4);
                    out_hex(b);
                }
                out("\n");
            }
        }
    }
    return 0;
}
#endif
