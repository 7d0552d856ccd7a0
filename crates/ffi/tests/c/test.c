/*
 * The C ABI from C: loads the shipped limits (the folder given as argv[1]), checks validity,
 * projection and the error paths, and times jl_is_valid. Exits 1 on the first failure.
 *
 *   cc -std=c11 -O2 -Wall -Wextra -Werror -Icrates/ffi/include crates/ffi/tests/c/test.c \
 *      -Ltarget/release -ljoint_limits_ffi -lm -o target/ffi-test
 */
#define _POSIX_C_SOURCE 199309L
#include "joint_limits.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

static int failures = 0;

#define CHECK(cond, ...)                                                                           \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            fprintf(stderr, "FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond);                        \
            fprintf(stderr, __VA_ARGS__);                                                          \
            fprintf(stderr, " (last error: %s)\n", jl_last_error());                               \
            failures++;                                                                            \
        }                                                                                          \
    } while (0)

/* A rotation of `angle` radians about the unit axis (x, y, z), as x y z w. */
static void axis_angle(float x, float y, float z, float angle, float q[4]) {
    float s = sinf(0.5f * angle);
    q[0] = x * s;
    q[1] = y * s;
    q[2] = z * s;
    q[3] = cosf(0.5f * angle);
}

static double now_s(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: %s LIMITS_DIR\n", argv[0]);
        return 2;
    }

    /* Errors: a NULL path, a missing folder; the message names it. */
    CHECK(jl_limits_load(NULL) == NULL, "NULL path");
    CHECK(strstr(jl_last_error(), "NULL") != NULL, "message '%s'", jl_last_error());
    CHECK(jl_limits_load("/no/such/limits") == NULL, "missing folder");
    CHECK(strstr(jl_last_error(), "/no/such/limits") != NULL, "message '%s'", jl_last_error());

    JlLimits *limits = jl_limits_load(argv[1]);
    if (limits == NULL) {
        fprintf(stderr, "FAIL: cannot load %s: %s\n", argv[1], jl_last_error());
        return 1;
    }
    int count = jl_joint_count(limits);
    CHECK(count == 14, "%d joints", count);
    int leg = jl_joint_index(limits, "RightUpLeg");
    CHECK(leg >= 0 && leg < count, "RightUpLeg at %d", leg);
    CHECK(strcmp(jl_joint_name(limits, leg), "RightUpLeg") == 0, "name");
    CHECK(jl_joint_index(limits, "Tail") == -1, "no such joint");
    CHECK(strstr(jl_last_error(), "Tail") != NULL, "message '%s'", jl_last_error());
    CHECK(jl_joint_index(limits, NULL) == -1, "NULL name");

    /* Every joint: a sweep of rotations; projections are valid, and valid rotations come
     * back unchanged with 0 moved. */
    int projected = 0, unchanged = 0;
    for (int j = 0; j < count; j++) {
        for (int k = 0; k < 64; k++) {
            float q[4], out[4], again[4], moved = -1.0f, moved_again = -1.0f;
            float ax = sinf(0.7f * k), ay = cosf(1.3f * k), az = sinf(0.3f * k + 1.0f);
            float n = sqrtf(ax * ax + ay * ay + az * az);
            axis_angle(ax / n, ay / n, az / n, 0.05f * k, q);
            float p = jl_probability(limits, j, q);
            int valid = jl_is_valid(limits, j, q);
            CHECK(p >= 0.0f && p <= 1.0f && (valid == 1) == (p >= 0.5f), "joint %d: p %f, valid %d", j, p, valid);
            int rc = jl_project(limits, j, q, out, &moved);
            CHECK(rc == 0 || rc == 1, "joint %d: jl_project returned %d", j, rc);
            float len = sqrtf(out[0] * out[0] + out[1] * out[1] + out[2] * out[2] + out[3] * out[3]);
            float dot = q[0] * out[0] + q[1] * out[1] + q[2] * out[2] + q[3] * out[3];
            CHECK(fabsf(len - 1.0f) < 1e-5f && dot >= 0.0f, "unit, in the input's hemisphere");
            CHECK(moved >= 0.0f && moved <= 3.1416f, "moved %f", moved);
            if (valid == 1) {
                unchanged++;
                CHECK(moved == 0.0f && memcmp(q, out, sizeof q) == 0, "joint %d: a valid rotation moved %f", j, moved);
            } else if (rc == 0) {
                projected++;
                CHECK(moved > 0.0f, "an invalid rotation moved");
                CHECK(jl_is_valid(limits, j, out) == 1, "joint %d: the projection is valid", j);
                CHECK(jl_project(limits, j, out, again, &moved_again) == 0 && moved_again == 0.0f, "projected again");
                CHECK(memcmp(out, again, sizeof out) == 0, "a projection is its own projection");
            }
        }
    }
    CHECK(projected > 100 && unchanged > 10, "%d projected, %d unchanged", projected, unchanged);

    /* Bad arguments: -1 everywhere, a message each time. */
    float good[4] = {0.0f, 0.0f, 0.0f, 1.0f}, out[4];
    float nan_q[4] = {NAN, 0.0f, 0.0f, 1.0f}, zero[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    CHECK(jl_is_valid(NULL, 0, good) == -1, "NULL handle");
    CHECK(strstr(jl_last_error(), "NULL") != NULL, "message");
    CHECK(jl_probability(NULL, 0, good) == -1.0f, "NULL handle");
    CHECK(jl_is_valid(limits, -1, good) == -1 && jl_is_valid(limits, count, good) == -1, "index");
    CHECK(strstr(jl_last_error(), "out of range") != NULL, "message '%s'", jl_last_error());
    CHECK(jl_is_valid(limits, 0, NULL) == -1, "NULL quaternion");
    CHECK(jl_is_valid(limits, 0, nan_q) == -1 && jl_probability(limits, 0, zero) == -1.0f, "NaN, zero");
    CHECK(jl_project(limits, 0, nan_q, out, NULL) == -1, "NaN projection");
    CHECK(jl_project(limits, 0, good, NULL, NULL) == -1, "NULL output");
    CHECK(jl_project(NULL, 0, good, out, NULL) == -1, "NULL handle projection");
    CHECK(jl_joint_count(NULL) == -1 && jl_joint_name(limits, count) == NULL, "count, name");

    /* Time per call (the fastest of 5 rounds of 10^6 calls on 1024 rotations). */
    static float qs[1024][4];
    for (int i = 0; i < 1024; i++) {
        float ax = sinf(0.618f * i), ay = cosf(0.377f * i), az = sinf(0.271f * i);
        float n = sqrtf(ax * ax + ay * ay + az * az) + 1e-6f;
        axis_angle(ax / n, ay / n, az / n, 2.0f * sinf(0.133f * i), qs[i]);
    }
    double best = 1e9;
    volatile int sink = 0;
    for (int round = 0; round < 5; round++) {
        double t = now_s();
        for (int i = 0; i < 1000000; i++) {
            sink += jl_is_valid(limits, leg, qs[i & 1023]);
        }
        double ns = (now_s() - t) * 1e9 / 1e6;
        if (ns < best) best = ns;
    }
    printf("jl_is_valid: %.1f ns per call (fastest of 5 rounds of 10^6 calls)\n", best);

    jl_limits_free(limits);
    jl_limits_free(NULL);
    if (failures) {
        fprintf(stderr, "%d check(s) failed\n", failures);
        return 1;
    }
    printf("C ABI test: all checks passed (%d projected, %d unchanged)\n", projected, unchanged);
    return 0;
}
