/*
 * joint_limits.h: the C ABI of joint-limits (learned 3D human joint limits).
 *
 * Quaternions are a joint's LOCAL rotation: the column-vector rotation of the joint relative
 * to its parent (global = parent_global * local), Hamilton convention, stored x, y, z, w (as
 * glam's Quat). Any length from 1e-10 on (shorter counts as zero); q and -q are one rotation.
 *
 * Every function is safe to call with NULL or out-of-range arguments: it returns its error
 * value and records a message, which jl_last_error() returns on the same thread. Rust panics
 * never cross this boundary. A JlLimits may be used from several threads at once; free it
 * once, after every other call on it has returned.
 */
#ifndef JOINT_LIMITS_H
#define JOINT_LIMITS_H

#ifdef __cplusplus
extern "C" {
#endif

/* A set of learned limits: one model per joint, loaded from a folder of .jlim files. */
typedef struct JlLimits JlLimits;

/* Loads every .jlim file of the folder `dir` (a non-empty UTF-8 path). A folder written by
 * train holds a manifest.jlset; its .jlim files must then be the ones it lists, each of the
 * length and CRC-32 it records, so a set with one model file swapped is refused. NULL on
 * error (see jl_last_error). */
JlLimits *jl_limits_load(const char *dir);

/* The message of the last error on this thread ("" if none): valid until the next call that
 * fails on this thread. Never NULL. */
const char *jl_last_error(void);

/* Frees limits returned by jl_limits_load; NULL is ignored. */
void jl_limits_free(JlLimits *limits);

/* The index of the joint called `name` (0 to jl_joint_count - 1; joints are indexed in the
 * byte order of their names), or -1 if there is none or an argument is bad. */
int jl_joint_index(const JlLimits *limits, const char *name);

/* The number of joints (at most INT_MAX), or -1 for a NULL handle. */
int jl_joint_count(const JlLimits *limits);

/* The name of joint `joint` (NUL-terminated, owned by `limits`), or NULL for bad arguments. */
const char *jl_joint_name(const JlLimits *limits, int joint);

/* The probability in [0, 1] that `q_xyzw` is a valid rotation of `joint` (the discriminator's;
 * 0 or 1 from the look-up map for a joint without one), or -1 for bad arguments: a NULL
 * handle or quaternion, an index out of range, a NaN, infinite or zero quaternion (length
 * below 1e-10). */
float jl_probability(const JlLimits *limits, int joint, const float q_xyzw[4]);

/* 1 if `q_xyzw` is a valid rotation of `joint` (probability >= 0.5, computed as the logit's
 * sign: for logits from about -2^-24, -5.96e-8, up to 0, whose float probability rounds to
 * 0.5, it is 0), 0 if not, -1 for bad arguments (as jl_probability). */
int jl_is_valid(const JlLimits *limits, int joint, const float q_xyzw[4]);

/* The nearest valid rotation to `q_in` under `joint`'s limits (judged as by jl_is_valid) into
 * `q_out` (unit length, in q_in's hemisphere; when q_in was valid, q_in itself, of its own
 * length; q_out may equal q_in), and the geodesic angle moved in radians into `*moved_rad` (if
 * moved_rad is not NULL; 0 when q_in was valid). Returns 0 on success; 1 if no rotation the
 * discriminator accepts was found near the look-up map's answer, which is returned instead
 * (valid by the map); -1 for bad arguments (as jl_probability, or a NULL q_out); -2 if the
 * joint's limits accept no rotation. */
int jl_project(const JlLimits *limits, int joint, const float q_in[4], float q_out[4], float *moved_rad);

#ifdef __cplusplus
}
#endif

#endif /* JOINT_LIMITS_H */
