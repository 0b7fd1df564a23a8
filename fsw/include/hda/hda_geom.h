/**
 * @file hda_geom.h
 * @brief Geometry: 3-vectors, 3x3 matrices, unit quaternions, rigid poses and
 *        a symmetric positive-definite 6x6 solver.
 *
 * Conventions (design brief section 3): quaternions are (w, x, y, z), Hamilton
 * product, active rotation; a pose maps sensor to landing-site frame,
 * p_L = R p_S + t. All geometry is double precision.
 */
#ifndef HDA_GEOM_H
#define HDA_GEOM_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hda_vec3 { double x, y, z; } hda_vec3_t;
/** Row-major 3x3 matrix: m[r][c]. */
typedef struct hda_mat3 { double m[3][3]; } hda_mat3_t;
/** Unit quaternion (w, x, y, z). */
typedef struct hda_quat { double w, x, y, z; } hda_quat_t;
/** Rigid pose, sensor to landing-site frame: p_L = R(q) p_S + t. */
typedef struct hda_pose { hda_quat_t q; hda_vec3_t t; } hda_pose_t;

hda_vec3_t hda_v3(double x, double y, double z);
hda_vec3_t hda_v3_add(hda_vec3_t a, hda_vec3_t b);
hda_vec3_t hda_v3_sub(hda_vec3_t a, hda_vec3_t b);
hda_vec3_t hda_v3_scale(hda_vec3_t a, double s);
double hda_v3_dot(hda_vec3_t a, hda_vec3_t b);
hda_vec3_t hda_v3_cross(hda_vec3_t a, hda_vec3_t b);
double hda_v3_norm(hda_vec3_t a);
/** Unit vector along a; returns the zero vector when |a| == 0. */
hda_vec3_t hda_v3_normalize(hda_vec3_t a);
/** 1 when every component is finite, else 0. */
int hda_v3_is_finite(hda_vec3_t a);

hda_mat3_t hda_m3_identity(void);
hda_mat3_t hda_m3_mul(const hda_mat3_t *a, const hda_mat3_t *b);
hda_mat3_t hda_m3_transpose(const hda_mat3_t *a);
hda_vec3_t hda_m3_apply(const hda_mat3_t *a, hda_vec3_t v);
/** Transpose applied: a^T v. */
hda_vec3_t hda_m3_apply_t(const hda_mat3_t *a, hda_vec3_t v);

hda_quat_t hda_q_identity(void);
/** Hamilton product a * b (apply b first, then a). */
hda_quat_t hda_q_mul(hda_quat_t a, hda_quat_t b);
hda_quat_t hda_q_conj(hda_quat_t a);
double hda_q_norm(hda_quat_t a);
/** Normalised quaternion with w >= 0; identity when the norm is zero or not finite. */
hda_quat_t hda_q_normalize(hda_quat_t a);
/** 1 when q is finite and |q| is within tol of 1. */
int hda_q_is_unit(hda_quat_t q, double tol);
hda_mat3_t hda_q_to_m3(hda_quat_t q);
/** Rotation matrix to unit quaternion (Shepperd's method), w >= 0. */
hda_quat_t hda_m3_to_q(const hda_mat3_t *r);
/** Rotate v by q. */
hda_vec3_t hda_q_rotate(hda_quat_t q, hda_vec3_t v);
/** Quaternion of the rotation vector w (axis * angle, radians): exp map. */
hda_quat_t hda_q_from_rotvec(hda_vec3_t w);
/** Rotation vector (axis * angle, angle in [0, pi]) of q: log map. */
hda_vec3_t hda_q_to_rotvec(hda_quat_t q);
/** Angle in radians of the rotation between a and b, in [0, pi]. */
double hda_q_angle_between(hda_quat_t a, hda_quat_t b);

hda_pose_t hda_pose_identity(void);
/** Composition a * b: p -> a(b(p)). */
hda_pose_t hda_pose_compose(const hda_pose_t *a, const hda_pose_t *b);
hda_pose_t hda_pose_inverse(const hda_pose_t *a);
hda_vec3_t hda_pose_apply(const hda_pose_t *a, hda_vec3_t p);
/**
 * Pose perturbed by a twist expressed in the landing-site frame: rotation
 * increment w (rotation vector) applied on the left, translation increment v:
 * R' = exp(w) R, t' = t + v.
 */
hda_pose_t hda_pose_apply_twist(const hda_pose_t *a, hda_vec3_t w, hda_vec3_t v);

/**
 * Solve A x = b for symmetric positive-definite 6x6 A (row-major, only the
 * lower triangle is read) by Cholesky factorisation. Returns HDA_OK, or
 * HDA_ERR_SINGULAR when a pivot is not positive or the ratio of the smallest
 * to the largest pivot is below rcond_min (so ill-conditioned systems are
 * refused, not solved), or HDA_ERR_NULL / HDA_ERR_NOT_FINITE.
 * When L_out is not NULL it receives the Cholesky factor (lower, row-major).
 */
int hda_solve6_spd(const double A[36], const double b[6], double x[6], double rcond_min, double L_out[36]);

/**
 * Symmetric eigen-decomposition of a 6x6 matrix by cyclic Jacobi (bounded
 * sweeps). evals ascending, evecs column k is the eigenvector of evals[k]
 * (row-major evecs[r*6+k]). Returns HDA_OK or an error when not converged.
 */
int hda_eig6_sym(const double A[36], double evals[6], double evecs[36]);

#ifdef __cplusplus
}
#endif

#endif /* HDA_GEOM_H */
