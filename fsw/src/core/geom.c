/* Geometry: vectors, matrices, quaternions, poses, 6x6 SPD solve, 6x6 Jacobi eigen. */
#include <math.h>
#include <string.h>

#include "hda/hda_geom.h"
#include "hda/hda_status.h"

hda_vec3_t hda_v3(double x, double y, double z)
{
    hda_vec3_t v;
    v.x = x;
    v.y = y;
    v.z = z;
    return v;
}

hda_vec3_t hda_v3_add(hda_vec3_t a, hda_vec3_t b) { return hda_v3(a.x + b.x, a.y + b.y, a.z + b.z); }
hda_vec3_t hda_v3_sub(hda_vec3_t a, hda_vec3_t b) { return hda_v3(a.x - b.x, a.y - b.y, a.z - b.z); }
hda_vec3_t hda_v3_scale(hda_vec3_t a, double s) { return hda_v3(a.x * s, a.y * s, a.z * s); }
double hda_v3_dot(hda_vec3_t a, hda_vec3_t b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

hda_vec3_t hda_v3_cross(hda_vec3_t a, hda_vec3_t b)
{
    return hda_v3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}

double hda_v3_norm(hda_vec3_t a) { return sqrt(hda_v3_dot(a, a)); }

hda_vec3_t hda_v3_normalize(hda_vec3_t a)
{
    double n = hda_v3_norm(a);
    if (!(n > 0.0)) {
        return hda_v3(0.0, 0.0, 0.0);
    }
    return hda_v3_scale(a, 1.0 / n);
}

int hda_v3_is_finite(hda_vec3_t a) { return isfinite(a.x) && isfinite(a.y) && isfinite(a.z); }

hda_mat3_t hda_m3_identity(void)
{
    hda_mat3_t r;
    memset(&r, 0, sizeof r);
    r.m[0][0] = 1.0;
    r.m[1][1] = 1.0;
    r.m[2][2] = 1.0;
    return r;
}

hda_mat3_t hda_m3_mul(const hda_mat3_t *a, const hda_mat3_t *b)
{
    hda_mat3_t r;
    int i, j, k;
    for (i = 0; i < 3; i++) {
        for (j = 0; j < 3; j++) {
            double s = 0.0;
            for (k = 0; k < 3; k++) {
                s += a->m[i][k] * b->m[k][j];
            }
            r.m[i][j] = s;
        }
    }
    return r;
}

hda_mat3_t hda_m3_transpose(const hda_mat3_t *a)
{
    hda_mat3_t r;
    int i, j;
    for (i = 0; i < 3; i++) {
        for (j = 0; j < 3; j++) {
            r.m[i][j] = a->m[j][i];
        }
    }
    return r;
}

hda_vec3_t hda_m3_apply(const hda_mat3_t *a, hda_vec3_t v)
{
    return hda_v3(a->m[0][0] * v.x + a->m[0][1] * v.y + a->m[0][2] * v.z,
                  a->m[1][0] * v.x + a->m[1][1] * v.y + a->m[1][2] * v.z,
                  a->m[2][0] * v.x + a->m[2][1] * v.y + a->m[2][2] * v.z);
}

hda_vec3_t hda_m3_apply_t(const hda_mat3_t *a, hda_vec3_t v)
{
    return hda_v3(a->m[0][0] * v.x + a->m[1][0] * v.y + a->m[2][0] * v.z,
                  a->m[0][1] * v.x + a->m[1][1] * v.y + a->m[2][1] * v.z,
                  a->m[0][2] * v.x + a->m[1][2] * v.y + a->m[2][2] * v.z);
}

hda_quat_t hda_q_identity(void)
{
    hda_quat_t q;
    q.w = 1.0;
    q.x = 0.0;
    q.y = 0.0;
    q.z = 0.0;
    return q;
}

hda_quat_t hda_q_mul(hda_quat_t a, hda_quat_t b)
{
    hda_quat_t r;
    r.w = a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z;
    r.x = a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y;
    r.y = a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x;
    r.z = a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w;
    return r;
}

hda_quat_t hda_q_conj(hda_quat_t a)
{
    a.x = -a.x;
    a.y = -a.y;
    a.z = -a.z;
    return a;
}

double hda_q_norm(hda_quat_t a) { return sqrt(a.w * a.w + a.x * a.x + a.y * a.y + a.z * a.z); }

hda_quat_t hda_q_normalize(hda_quat_t a)
{
    double n = hda_q_norm(a);
    if (!(n > 0.0) || !isfinite(n)) {
        return hda_q_identity();
    }
    if (a.w < 0.0) {
        n = -n;
    }
    a.w /= n;
    a.x /= n;
    a.y /= n;
    a.z /= n;
    return a;
}

int hda_q_is_unit(hda_quat_t q, double tol)
{
    double n;
    if (!isfinite(q.w) || !isfinite(q.x) || !isfinite(q.y) || !isfinite(q.z)) {
        return 0;
    }
    n = hda_q_norm(q);
    return fabs(n - 1.0) <= tol;
}

hda_mat3_t hda_q_to_m3(hda_quat_t q)
{
    hda_mat3_t r;
    double w = q.w, x = q.x, y = q.y, z = q.z;
    r.m[0][0] = 1.0 - 2.0 * (y * y + z * z);
    r.m[0][1] = 2.0 * (x * y - w * z);
    r.m[0][2] = 2.0 * (x * z + w * y);
    r.m[1][0] = 2.0 * (x * y + w * z);
    r.m[1][1] = 1.0 - 2.0 * (x * x + z * z);
    r.m[1][2] = 2.0 * (y * z - w * x);
    r.m[2][0] = 2.0 * (x * z - w * y);
    r.m[2][1] = 2.0 * (y * z + w * x);
    r.m[2][2] = 1.0 - 2.0 * (x * x + y * y);
    return r;
}

hda_quat_t hda_m3_to_q(const hda_mat3_t *r)
{
    hda_quat_t q;
    double tr = r->m[0][0] + r->m[1][1] + r->m[2][2];
    if (tr > 0.0) {
        double s = sqrt(tr + 1.0) * 2.0;
        q.w = 0.25 * s;
        q.x = (r->m[2][1] - r->m[1][2]) / s;
        q.y = (r->m[0][2] - r->m[2][0]) / s;
        q.z = (r->m[1][0] - r->m[0][1]) / s;
    } else if (r->m[0][0] > r->m[1][1] && r->m[0][0] > r->m[2][2]) {
        double s = sqrt(1.0 + r->m[0][0] - r->m[1][1] - r->m[2][2]) * 2.0;
        q.w = (r->m[2][1] - r->m[1][2]) / s;
        q.x = 0.25 * s;
        q.y = (r->m[0][1] + r->m[1][0]) / s;
        q.z = (r->m[0][2] + r->m[2][0]) / s;
    } else if (r->m[1][1] > r->m[2][2]) {
        double s = sqrt(1.0 + r->m[1][1] - r->m[0][0] - r->m[2][2]) * 2.0;
        q.w = (r->m[0][2] - r->m[2][0]) / s;
        q.x = (r->m[0][1] + r->m[1][0]) / s;
        q.y = 0.25 * s;
        q.z = (r->m[1][2] + r->m[2][1]) / s;
    } else {
        double s = sqrt(1.0 + r->m[2][2] - r->m[0][0] - r->m[1][1]) * 2.0;
        q.w = (r->m[1][0] - r->m[0][1]) / s;
        q.x = (r->m[0][2] + r->m[2][0]) / s;
        q.y = (r->m[1][2] + r->m[2][1]) / s;
        q.z = 0.25 * s;
    }
    return hda_q_normalize(q);
}

hda_vec3_t hda_q_rotate(hda_quat_t q, hda_vec3_t v)
{
    hda_mat3_t r = hda_q_to_m3(q);
    return hda_m3_apply(&r, v);
}

hda_quat_t hda_q_from_rotvec(hda_vec3_t w)
{
    hda_quat_t q;
    double th = hda_v3_norm(w);
    double s;
    if (th < 1e-12) {
        /* second-order series of sin(th/2)/th and cos(th/2) */
        s = 0.5 - th * th / 48.0;
        q.w = 1.0 - th * th / 8.0;
    } else {
        s = sin(0.5 * th) / th;
        q.w = cos(0.5 * th);
    }
    q.x = w.x * s;
    q.y = w.y * s;
    q.z = w.z * s;
    return hda_q_normalize(q);
}

hda_vec3_t hda_q_to_rotvec(hda_quat_t q)
{
    double vn, th;
    q = hda_q_normalize(q); /* w >= 0: angle in [0, pi] */
    vn = sqrt(q.x * q.x + q.y * q.y + q.z * q.z);
    if (vn < 1e-12) {
        return hda_v3(2.0 * q.x, 2.0 * q.y, 2.0 * q.z);
    }
    th = 2.0 * atan2(vn, q.w);
    return hda_v3(q.x * th / vn, q.y * th / vn, q.z * th / vn);
}

double hda_q_angle_between(hda_quat_t a, hda_quat_t b)
{
    hda_quat_t d = hda_q_mul(hda_q_conj(a), b);
    return hda_v3_norm(hda_q_to_rotvec(d));
}

hda_pose_t hda_pose_identity(void)
{
    hda_pose_t p;
    p.q = hda_q_identity();
    p.t = hda_v3(0.0, 0.0, 0.0);
    return p;
}

hda_pose_t hda_pose_compose(const hda_pose_t *a, const hda_pose_t *b)
{
    hda_pose_t r;
    r.q = hda_q_normalize(hda_q_mul(a->q, b->q));
    r.t = hda_v3_add(hda_q_rotate(a->q, b->t), a->t);
    return r;
}

hda_pose_t hda_pose_inverse(const hda_pose_t *a)
{
    hda_pose_t r;
    r.q = hda_q_conj(a->q);
    r.t = hda_v3_scale(hda_q_rotate(r.q, a->t), -1.0);
    return r;
}

hda_vec3_t hda_pose_apply(const hda_pose_t *a, hda_vec3_t p) { return hda_v3_add(hda_q_rotate(a->q, p), a->t); }

hda_pose_t hda_pose_apply_twist(const hda_pose_t *a, hda_vec3_t w, hda_vec3_t v)
{
    hda_pose_t r;
    r.q = hda_q_normalize(hda_q_mul(hda_q_from_rotvec(w), a->q));
    r.t = hda_v3_add(a->t, v);
    return r;
}

int hda_solve6_spd(const double A[36], const double b[6], double x[6], double rcond_min, double L_out[36])
{
    double L[36];
    double y[6];
    double dmax = 0.0, dmin = 0.0;
    int i, j, k;

    if (A == NULL || b == NULL || x == NULL) {
        return HDA_ERR_NULL;
    }
    if (!isfinite(rcond_min) || rcond_min < 0.0) {
        return HDA_ERR_RANGE;
    }
    for (i = 0; i < 36; i++) {
        if (!isfinite(A[i])) {
            return HDA_ERR_NOT_FINITE;
        }
        L[i] = 0.0;
    }
    for (i = 0; i < 6; i++) {
        if (!isfinite(b[i])) {
            return HDA_ERR_NOT_FINITE;
        }
    }
    for (j = 0; j < 6; j++) {
        double d = A[j * 6 + j];
        for (k = 0; k < j; k++) {
            d -= L[j * 6 + k] * L[j * 6 + k];
        }
        if (!(d > 0.0)) {
            return HDA_ERR_SINGULAR;
        }
        if (j == 0 || d > dmax) {
            dmax = d;
        }
        if (j == 0 || d < dmin) {
            dmin = d;
        }
        L[j * 6 + j] = sqrt(d);
        for (i = j + 1; i < 6; i++) {
            double s = A[i * 6 + j];
            for (k = 0; k < j; k++) {
                s -= L[i * 6 + k] * L[j * 6 + k];
            }
            L[i * 6 + j] = s / L[j * 6 + j];
        }
    }
    /* pivots d_j are the squares of L's diagonal: their ratio bounds 1/cond */
    if (dmin < rcond_min * dmax) {
        return HDA_ERR_SINGULAR;
    }
    for (i = 0; i < 6; i++) {
        double s = b[i];
        for (k = 0; k < i; k++) {
            s -= L[i * 6 + k] * y[k];
        }
        y[i] = s / L[i * 6 + i];
    }
    for (i = 5; i >= 0; i--) {
        double s = y[i];
        for (k = i + 1; k < 6; k++) {
            s -= L[k * 6 + i] * x[k];
        }
        x[i] = s / L[i * 6 + i];
    }
    if (L_out != NULL) {
        memcpy(L_out, L, sizeof L);
    }
    return HDA_OK;
}

#define HDA_JACOBI_MAX_SWEEPS 60

int hda_eig6_sym(const double A[36], double evals[6], double evecs[36])
{
    double a[36];
    int i, j, k, sweep;

    if (A == NULL || evals == NULL || evecs == NULL) {
        return HDA_ERR_NULL;
    }
    for (i = 0; i < 36; i++) {
        if (!isfinite(A[i])) {
            return HDA_ERR_NOT_FINITE;
        }
    }
    for (i = 0; i < 6; i++) {
        for (j = 0; j < 6; j++) {
            a[i * 6 + j] = 0.5 * (A[i * 6 + j] + A[j * 6 + i]);
            evecs[i * 6 + j] = (i == j) ? 1.0 : 0.0;
        }
    }
    for (sweep = 0; sweep < HDA_JACOBI_MAX_SWEEPS; sweep++) {
        double off = 0.0, diag = 0.0;
        for (i = 0; i < 6; i++) {
            diag += a[i * 6 + i] * a[i * 6 + i];
            for (j = i + 1; j < 6; j++) {
                off += a[i * 6 + j] * a[i * 6 + j];
            }
        }
        if (off <= 1e-30 * diag || off == 0.0) {
            break;
        }
        for (i = 0; i < 5; i++) {
            for (j = i + 1; j < 6; j++) {
                double apq = a[i * 6 + j];
                double theta, t, c, s;
                if (fabs(apq) < 1e-300) {
                    continue;
                }
                theta = (a[j * 6 + j] - a[i * 6 + i]) / (2.0 * apq);
                t = (theta >= 0.0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1.0));
                c = 1.0 / sqrt(t * t + 1.0);
                s = t * c;
                for (k = 0; k < 6; k++) {
                    double aki = a[k * 6 + i], akj = a[k * 6 + j];
                    a[k * 6 + i] = c * aki - s * akj;
                    a[k * 6 + j] = s * aki + c * akj;
                }
                for (k = 0; k < 6; k++) {
                    double aik = a[i * 6 + k], ajk = a[j * 6 + k];
                    a[i * 6 + k] = c * aik - s * ajk;
                    a[j * 6 + k] = s * aik + c * ajk;
                }
                for (k = 0; k < 6; k++) {
                    double vki = evecs[k * 6 + i], vkj = evecs[k * 6 + j];
                    evecs[k * 6 + i] = c * vki - s * vkj;
                    evecs[k * 6 + j] = s * vki + c * vkj;
                }
            }
        }
    }
    if (sweep >= HDA_JACOBI_MAX_SWEEPS) {
        return HDA_ERR_SINGULAR;
    }
    for (i = 0; i < 6; i++) {
        evals[i] = a[i * 6 + i];
    }
    /* sort ascending (insertion sort, bounded) */
    for (i = 1; i < 6; i++) {
        for (j = i; j > 0 && evals[j - 1] > evals[j]; j--) {
            double tv = evals[j];
            evals[j] = evals[j - 1];
            evals[j - 1] = tv;
            for (k = 0; k < 6; k++) {
                double te = evecs[k * 6 + j];
                evecs[k * 6 + j] = evecs[k * 6 + j - 1];
                evecs[k * 6 + j - 1] = te;
            }
        }
    }
    return HDA_OK;
}
