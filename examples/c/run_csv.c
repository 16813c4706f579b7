/*
 * run_csv IN.csv OUT.csv [--filter robust|mahony|madgwick] [--double]
 *
 * Runs one filter of the attitude library over a plain CSV log in the project's layout
 * (../shared/FORMAT.md: a header line, then t, gyr_x, gyr_y, gyr_z, acc_x, acc_y, acc_z and
 * optionally mag_x, mag_y, mag_z, found by name; other columns ignored; SI units) and writes
 * t,q_w,q_x,q_y,q_z for every row: the same as `attitude run IN.csv --filter NAME`.
 *
 * The time step of row k is t_k - t_(k-1); row 0 takes the first interval, as `attitude run`
 * does. An empty or NaN cell of a sensor whose columns exist is passed as NaN (the filter skips
 * it and says so in its status); a sensor without columns is passed as NULL (no sample).
 * Float (the default, as on a microcontroller) or double precision (--double).
 */
#include "attitude.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_LINE 65536
#define MAX_COLS 256

enum { T, GX, GY, GZ, AX, AY, AZ, MX, MY, MZ, NCOL };
static const char *NAMES[NCOL] = {"t",     "gyr_x", "gyr_y", "gyr_z", "acc_x",
                                  "acc_y", "acc_z", "mag_x", "mag_y", "mag_z"};

typedef struct {
    double v[NCOL];
} Row;

static int die(const char *msg, const char *arg) {
    fprintf(stderr, "run_csv: %s%s%s\n", msg, arg ? ": " : "", arg ? arg : "");
    return 1;
}

/* Splits a line at commas in place; returns the number of fields. */
static int split(char *line, char **fields) {
    int n = 0;
    char *p = line;
    line[strcspn(line, "\r\n")] = 0;
    for (;;) {
        if (n == MAX_COLS) return n;
        fields[n++] = p;
        char *c = strchr(p, ',');
        if (!c) return n;
        *c = 0;
        p = c + 1;
    }
}

static char *trim(char *s) {
    while (*s == ' ' || *s == '\t') s++;
    size_t n = strlen(s);
    while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t')) s[--n] = 0;
    return s;
}

/* A cell as a number: empty or unparsable text is NaN (a missing value). */
static double cell(char *s) {
    s = trim(s);
    if (!*s) return NAN;
    char *end;
    double v = strtod(s, &end);
    return *trim(end) ? NAN : v;
}

/* The whole log in memory (rows of the ten columns; absent columns are NaN). */
static Row *read_log(const char *path, size_t *n_rows, int *has_acc, int *has_mag) {
    FILE *f = fopen(path, "r");
    if (!f) {
        perror(path);
        return NULL;
    }
    static char line[MAX_LINE];
    char *fields[MAX_COLS];
    int idx[NCOL];
    if (!fgets(line, sizeof line, f)) {
        fclose(f);
        die("no header line", path);
        return NULL;
    }
    int nf = split(line, fields);
    for (int c = 0; c < NCOL; c++) {
        idx[c] = -1;
        for (int k = 0; k < nf; k++)
            if (strcmp(trim(fields[k]), NAMES[c]) == 0) idx[c] = k;
    }
    for (int c = T; c <= GZ; c++)
        if (idx[c] < 0) {
            fclose(f);
            die("missing column", NAMES[c]);
            return NULL;
        }
    *has_acc = idx[AX] >= 0 && idx[AY] >= 0 && idx[AZ] >= 0;
    *has_mag = idx[MX] >= 0 && idx[MY] >= 0 && idx[MZ] >= 0;
    size_t cap = 4096, n = 0;
    Row *rows = malloc(cap * sizeof *rows);
    while (rows && fgets(line, sizeof line, f)) {
        if (line[strspn(line, " \t\r\n")] == 0) continue; /* blank line */
        if (n == cap) {
            cap *= 2;
            Row *r = realloc(rows, cap * sizeof *rows);
            if (!r) break;
            rows = r;
        }
        nf = split(line, fields);
        for (int c = 0; c < NCOL; c++) rows[n].v[c] = (idx[c] >= 0 && idx[c] < nf) ? cell(fields[idx[c]]) : NAN;
        n++;
    }
    fclose(f);
    *n_rows = n;
    return rows;
}

static double dt_of(const Row *rows, size_t n, size_t k) {
    if (k > 0) return rows[k].v[T] - rows[k - 1].v[T];
    return n > 1 ? rows[1].v[T] - rows[0].v[T] : NAN;
}

/* One run in precision T_ (float or double) with the named filter's default settings. */
#define RUN(p, P, T_, FMT)                                                                           \
    static int run_##P(const char *filter, const Row *rows, size_t n, int has_acc, int has_mag,   \
                       FILE *out) {                                                               \
        AttRobust##P robust;                                                                      \
        AttMahony##P mahony;                                                                      \
        AttMadgwick##P madgwick;                                                                  \
        int which = strcmp(filter, "robust") == 0 ? 0 : strcmp(filter, "mahony") == 0 ? 1 : 2;    \
        int rc;                                                                                   \
        if (which == 0) {                                                                         \
            AttRobustSettings##P s;                                                               \
            att_robust_##p##_default_settings(&s);                                                \
            rc = att_robust_##p##_init(&robust, &s);                                              \
        } else if (which == 1) {                                                                  \
            AttMahonySettings##P s;                                                               \
            att_mahony_##p##_default_settings(&s);                                                \
            rc = att_mahony_##p##_init(&mahony, &s);                                              \
        } else {                                                                                  \
            AttMadgwickSettings##P s;                                                             \
            att_madgwick_##p##_default_settings(&s);                                              \
            rc = att_madgwick_##p##_init(&madgwick, &s);                                          \
        }                                                                                         \
        if (rc != ATT_OK) return die("filter initialization failed", filter);                     \
        fprintf(out, "t,q_w,q_x,q_y,q_z\n");                                                      \
        for (size_t k = 0; k < n; k++) {                                                          \
            const double *v = rows[k].v;                                                          \
            T_ gyr[3] = {(T_)v[GX], (T_)v[GY], (T_)v[GZ]};                                        \
            T_ acc[3] = {(T_)v[AX], (T_)v[AY], (T_)v[AZ]};                                        \
            T_ mag[3] = {(T_)v[MX], (T_)v[MY], (T_)v[MZ]};                                        \
            const T_ *a = has_acc ? acc : NULL, *m = has_mag ? mag : NULL;                        \
            T_ dt = (T_)dt_of(rows, n, k), q[4];                                                  \
            if (which == 0) {                                                                     \
                rc = att_robust_##p##_update(&robust, gyr, a, m, dt);                             \
                att_robust_##p##_get_quaternion(&robust, q);                                      \
            } else if (which == 1) {                                                              \
                rc = att_mahony_##p##_update(&mahony, gyr, a, m, dt);                             \
                att_mahony_##p##_get_quaternion(&mahony, q);                                      \
            } else {                                                                              \
                rc = att_madgwick_##p##_update(&madgwick, gyr, a, m, dt);                         \
                att_madgwick_##p##_get_quaternion(&madgwick, q);                                  \
            }                                                                                     \
            if (rc < 0) return die("update failed", filter);                                      \
            fprintf(out, "%.17g," FMT "," FMT "," FMT "," FMT "\n", v[T], (double)q[0],           \
                    (double)q[1], (double)q[2], (double)q[3]);                                    \
        }                                                                                         \
        return 0;                                                                                 \
    }

/* %.9g round-trips a float, %.17g a double. */
RUN(f32, F32, float, "%.9g")
RUN(f64, F64, double, "%.17g")

int main(int argc, char **argv) {
    const char *in = NULL, *out_path = NULL, *filter = "robust";
    int dbl = 0;
    for (int k = 1; k < argc; k++) {
        if (strcmp(argv[k], "--double") == 0) {
            dbl = 1;
        } else if (strcmp(argv[k], "--filter") == 0 && k + 1 < argc) {
            filter = argv[++k];
        } else if (argv[k][0] == '-' && argv[k][1] == '-') {
            return die("unknown option", argv[k]);
        } else if (!in) {
            in = argv[k];
        } else if (!out_path) {
            out_path = argv[k];
        } else {
            return die("too many arguments", argv[k]);
        }
    }
    if (!in || !out_path) {
        fprintf(stderr,
                "usage: run_csv IN.csv OUT.csv [--filter robust|mahony|madgwick] [--double]\n");
        return 2;
    }
    if (strcmp(filter, "robust") && strcmp(filter, "mahony") && strcmp(filter, "madgwick"))
        return die("unknown filter (robust, mahony or madgwick)", filter);
    size_t n = 0;
    int has_acc = 0, has_mag = 0;
    Row *rows = read_log(in, &n, &has_acc, &has_mag);
    if (!rows) return 1;
    FILE *out = fopen(out_path, "w");
    if (!out) {
        perror(out_path);
        free(rows);
        return 1;
    }
    int rc = dbl ? run_F64(filter, rows, n, has_acc, has_mag, out)
                 : run_F32(filter, rows, n, has_acc, has_mag, out);
    if (fclose(out) != 0) rc = die("cannot write", out_path);
    free(rows);
    return rc;
}
