/*
 * flight_loop: the tutorial's flight-controller loop with this library inside.
 *
 * The tutorial (quadcopter attitude solving with quaternions) runs, at a fixed rate, "read the
 * sensors, IMUupdate, use the attitude": IMUupdate normalizes the accelerometer, takes gravity in the body frame from the
 * quaternion, forms the cross-product error, integrates it (Ki), corrects the gyro (Kp) and
 * integrates the quaternion with first-order Runge-Kutta. Here IMUupdate calls the library: the
 * default (robust) filter, and beside it the library's Mahony filter (the tutorial's algorithm, Kp 2,
 * Ki 0.1 s^-2 = the tutorial's 0.001 per sample at 100 Hz).
 *
 * The loop runs at 1 kHz for 60 s against a simulated MPU-style sensor: a hovering, wobbling
 * attitude in closed form (ZYX Euler angles, sums of sines), its exact body rates, a gyro bias of
 * (1.15, -0.57, 0.86) deg/s, white noise on both sensors and motor vibration on the
 * accelerometer. It prints the attitude every second and, at the end, each filter's tilt error
 * (angle between the true and the estimated up direction; heading is not observable without a
 * magnetometer, as in the tutorial) after a 5 s settling time.
 */
#include "attitude.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>

#define RATE_HZ 1000
#define DURATION_S 60
#define SETTLE_S 5
#define G 9.81
#define DEG (180.0 / 3.14159265358979323846)

/* ---- the simulated sensor ---- */

static uint64_t rng = 0x853c49e6748fea9bULL;
static double gauss(void) {
    /* xorshift64*, sum of 12 uniforms minus 6: unit variance, close to Gaussian */
    double s = 0;
    for (int k = 0; k < 12; k++) {
        rng ^= rng >> 12;
        rng ^= rng << 25;
        rng ^= rng >> 27;
        s += (double)((rng * 0x2545F4914F6CDD1DULL) >> 11) / 9007199254740992.0;
    }
    return s - 6;
}

/* The true attitude at time t: roll, pitch, yaw (rad) and their rates. */
static void truth(double t, double e[3], double de[3]) {
    e[0] = 0.30 * sin(1.1 * t);
    de[0] = 0.33 * cos(1.1 * t);
    e[1] = 0.20 * sin(0.7 * t + 0.5);
    de[1] = 0.14 * cos(0.7 * t + 0.5);
    e[2] = 0.50 * sin(0.3 * t);
    de[2] = 0.15 * cos(0.3 * t);
}

/* Gravity's direction ("up") in the body frame for ZYX Euler angles: the third row of R. */
static void up_from_euler(const double e[3], double up[3]) {
    up[0] = -sin(e[1]);
    up[1] = cos(e[1]) * sin(e[0]);
    up[2] = cos(e[1]) * cos(e[0]);
}

/* One sensor read: the gyro (body rates from the Euler rates, plus bias and noise) and the
 * accelerometer (gravity in the body frame, plus vibration and noise), as floats like an MCU's. */
static void sensor_read(double t, float gyr[3], float acc[3]) {
    double e[3], de[3], up[3];
    truth(t, e, de);
    const double sr = sin(e[0]), cr = cos(e[0]), sp = sin(e[1]), cp = cos(e[1]);
    const double w[3] = {de[0] - de[2] * sp, de[1] * cr + de[2] * cp * sr,
                         -de[1] * sr + de[2] * cp * cr};
    const double bias[3] = {0.020, -0.010, 0.015};
    up_from_euler(e, up);
    for (int k = 0; k < 3; k++) {
        gyr[k] = (float)(w[k] + bias[k] + 0.003 * gauss());
        double vibration = 0.3 * sin(2 * 3.14159265358979323846 * 180.0 * t + k);
        acc[k] = (float)(G * up[k] + vibration + 0.05 * gauss());
    }
}

/* ---- the tutorial's loop, with the library inside IMUupdate ---- */

static AttRobustF32 robust; /* statically allocated: no heap on the MCU */
static AttMahonyF32 mahony;

static void IMUupdate(const float gyr[3], const float acc[3], float dt_s) {
    att_robust_f32_update(&robust, gyr, acc, NULL, dt_s);
    att_mahony_f32_update(&mahony, gyr, acc, NULL, dt_s);
}

/* Angle between the true and the estimated up direction, degrees. */
static double tilt_error_deg(const float q[4], double t) {
    double e[3], de[3], up[3];
    truth(t, e, de);
    up_from_euler(e, up);
    /* the tutorial's vector_gravity: the body-frame up direction from q (w, x, y, z) */
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    const double est[3] = {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)};
    double dot = up[0] * est[0] + up[1] * est[1] + up[2] * est[2];
    double n = sqrt(est[0] * est[0] + est[1] * est[1] + est[2] * est[2]);
    dot /= n;
    return acos(dot > 1 ? 1 : dot < -1 ? -1 : dot) * DEG;
}

int main(void) {
    AttRobustSettingsF32 rs;
    AttMahonySettingsF32 ms;
    att_robust_f32_default_settings(&rs);
    att_mahony_f32_default_settings(&ms);
    if (att_robust_f32_init(&robust, &rs) != ATT_OK || att_mahony_f32_init(&mahony, &ms) != ATT_OK) {
        fprintf(stderr, "flight_loop: initialization failed\n");
        return 1;
    }
    const float dt_s = 1.0f / RATE_HZ;
    double sum2[2] = {0, 0}, max[2] = {0, 0};
    long n = 0;
    printf("%6s %9s %9s %9s %14s %14s\n", "t s", "roll deg", "pitch deg", "yaw deg", "robust err deg",
           "mahony err deg");
    for (long tick = 0; tick < (long)DURATION_S * RATE_HZ; tick++) { /* the fixed-rate loop */
        const double t = (double)tick / RATE_HZ;
        float gyr[3], acc[3], q[2][4], rpy[3];
        sensor_read(t, gyr, acc);
        IMUupdate(gyr, acc, dt_s);
        att_robust_f32_get_quaternion(&robust, q[0]); /* the attitude out, to the controller */
        att_mahony_f32_get_quaternion(&mahony, q[1]);
        double err[2] = {tilt_error_deg(q[0], t), tilt_error_deg(q[1], t)};
        if (t >= SETTLE_S) {
            for (int f = 0; f < 2; f++) {
                sum2[f] += err[f] * err[f];
                if (err[f] > max[f]) max[f] = err[f];
            }
            n++;
        }
        if (tick % RATE_HZ == 0) {
            att_robust_f32_get_euler(&robust, rpy);
            printf("%6.1f %9.3f %9.3f %9.3f %14.3f %14.3f\n", t, rpy[0] * DEG, rpy[1] * DEG,
                   rpy[2] * DEG, err[0], err[1]);
        }
    }
    printf("robust: tilt error after %d s: RMS %.3f deg, max %.3f deg\n", SETTLE_S,
           sqrt(sum2[0] / n), max[0]);
    printf("mahony: tilt error after %d s: RMS %.3f deg, max %.3f deg\n", SETTLE_S,
           sqrt(sum2[1] / n), max[1]);
    return 0;
}
