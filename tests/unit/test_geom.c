/* Unit tests of fsw/src/core/geom.c: vectors, quaternions, poses, 6x6 solve and eigen. */
#include "hda_test.h"
#include "hda/hda_geom.h"
#include "hda/hda_status.h"

static hda_quat_t q_axis_angle(double ax, double ay, double az, double ang)
{
    hda_vec3_t a = hda_v3_normalize(hda_v3(ax, ay, az));
    hda_quat_t q;
    q.w = cos(ang / 2);
    q.x = a.x * sin(ang / 2);
    q.y = a.y * sin(ang / 2);
    q.z = a.z * sin(ang / 2);
    return q;
}

static void test_vectors(void **state)
{
    hda_vec3_t a = hda_v3(1, 2, 3), b = hda_v3(-4, 5, 0.5);
    hda_vec3_t c = hda_v3_cross(a, b);
    (void)state;
    assert_near(hda_v3_dot(a, b), -4 + 10 + 1.5, 1e-15);
    assert_near(hda_v3_dot(c, a), 0, 1e-12);
    assert_near(hda_v3_dot(c, b), 0, 1e-12);
    assert_near(c.x, 2 * 0.5 - 3 * 5, 1e-15);
    assert_near(hda_v3_norm(hda_v3_normalize(b)), 1, 1e-15);
    assert_near(hda_v3_norm(hda_v3_normalize(hda_v3(0, 0, 0))), 0, 0);
    assert_false(hda_v3_is_finite(hda_v3(0, NAN, 0)));
    assert_false(hda_v3_is_finite(hda_v3(INFINITY, 0, 0)));
    assert_true(hda_v3_is_finite(a));
}

static void test_quat_rotation_known(void **state)
{
    /* 90 degrees about z takes x to y */
    hda_quat_t q = q_axis_angle(0, 0, 1, M_PI / 2);
    hda_vec3_t r = hda_q_rotate(q, hda_v3(1, 0, 0));
    (void)state;
    assert_near(r.x, 0, 1e-15);
    assert_near(r.y, 1, 1e-15);
    assert_near(r.z, 0, 1e-15);
    /* 180 degrees about x takes z to -z */
    r = hda_q_rotate(q_axis_angle(1, 0, 0, M_PI), hda_v3(0, 0, 1));
    assert_near(r.z, -1, 1e-15);
}

static void test_quat_matrix_round_trip(void **state)
{
    double angles[] = {0.0, 1e-9, 0.3, 1.5, 3.0, M_PI - 1e-6};
    double axes[][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 2, 3}, {-1, 0.5, 0.2}, {0.1, -0.1, -1}};
    size_t i, k;
    (void)state;
    for (i = 0; i < sizeof angles / sizeof angles[0]; i++) {
        for (k = 0; k < 6; k++) {
            hda_quat_t q = hda_q_normalize(q_axis_angle(axes[k][0], axes[k][1], axes[k][2], angles[i]));
            hda_mat3_t m = hda_q_to_m3(q);
            hda_mat3_t mt = hda_m3_transpose(&m);
            hda_mat3_t id = hda_m3_mul(&m, &mt);
            hda_quat_t q2 = hda_m3_to_q(&m);
            int r, c;
            for (r = 0; r < 3; r++) {
                for (c = 0; c < 3; c++) {
                    assert_near(id.m[r][c], r == c ? 1.0 : 0.0, 1e-14);
                }
            }
            assert_near(q2.w, q.w, 1e-12);
            assert_near(q2.x, q.x, 1e-12);
            assert_near(q2.y, q.y, 1e-12);
            assert_near(q2.z, q.z, 1e-12);
        }
    }
}

static void test_quat_product_is_composition(void **state)
{
    hda_quat_t a = q_axis_angle(1, 2, 3, 0.7), b = q_axis_angle(-2, 0.5, 1, 1.1);
    hda_vec3_t v = hda_v3(0.3, -1.2, 2.0);
    hda_vec3_t r1 = hda_q_rotate(hda_q_mul(a, b), v);
    hda_vec3_t r2 = hda_q_rotate(a, hda_q_rotate(b, v));
    (void)state;
    assert_near(r1.x, r2.x, 1e-14);
    assert_near(r1.y, r2.y, 1e-14);
    assert_near(r1.z, r2.z, 1e-14);
    assert_near(hda_q_angle_between(a, a), 0, 1e-12);
    assert_near(hda_q_angle_between(hda_q_identity(), q_axis_angle(0, 1, 0, 0.25)), 0.25, 1e-12);
}

static void test_rotvec_round_trip(void **state)
{
    hda_vec3_t ws[] = {{0, 0, 0}, {1e-10, -2e-10, 3e-10}, {0.01, 0.02, -0.03}, {1.0, -0.5, 0.25}, {0, 3.0, 0}};
    size_t i;
    (void)state;
    for (i = 0; i < sizeof ws / sizeof ws[0]; i++) {
        hda_vec3_t w2 = hda_q_to_rotvec(hda_q_from_rotvec(ws[i]));
        assert_near(w2.x, ws[i].x, 1e-12);
        assert_near(w2.y, ws[i].y, 1e-12);
        assert_near(w2.z, ws[i].z, 1e-12);
    }
    /* small-angle twist: exp(w) v ~ v + w x v */
    {
        hda_vec3_t w = hda_v3(1e-4, -2e-4, 3e-4), v = hda_v3(10, 20, 30);
        hda_vec3_t r = hda_q_rotate(hda_q_from_rotvec(w), v);
        hda_vec3_t l = hda_v3_add(v, hda_v3_cross(w, v));
        assert_near(r.x, l.x, 1e-5);
        assert_near(r.y, l.y, 1e-5);
        assert_near(r.z, l.z, 1e-5);
    }
}

static void test_quat_unit_check(void **state)
{
    hda_quat_t q = {1.0, 0.0, 0.0, 0.0};
    (void)state;
    assert_true(hda_q_is_unit(q, 1e-9));
    q.w = 1.01;
    assert_false(hda_q_is_unit(q, 1e-3));
    q.w = NAN;
    assert_false(hda_q_is_unit(q, 1e-3));
    q = hda_q_normalize(q);
    assert_near(q.w, 1.0, 0); /* non-finite -> identity */
    q.w = -0.5;
    q.x = 0.5;
    q.y = -0.5;
    q.z = 0.5;
    q = hda_q_normalize(q);
    assert_true(q.w > 0.0); /* sign fixed: w >= 0 */
}

static void test_pose_inverse_compose(void **state)
{
    hda_pose_t a, b, ai, id, ab;
    hda_vec3_t p = hda_v3(1.5, -2.5, 100.0), p1, p2;
    (void)state;
    a.q = q_axis_angle(0.2, 1, -0.3, 0.4);
    a.t = hda_v3(10, -20, 500);
    b.q = q_axis_angle(1, 0, 0, -0.2);
    b.t = hda_v3(-1, 2, 3);
    ai = hda_pose_inverse(&a);
    id = hda_pose_compose(&a, &ai);
    assert_near(id.t.x, 0, 1e-12);
    assert_near(id.t.y, 0, 1e-12);
    assert_near(id.t.z, 0, 1e-12);
    assert_near(hda_q_angle_between(id.q, hda_q_identity()), 0, 1e-12);
    ab = hda_pose_compose(&a, &b);
    p1 = hda_pose_apply(&ab, p);
    p2 = hda_pose_apply(&a, hda_pose_apply(&b, p));
    assert_near(p1.x, p2.x, 1e-10);
    assert_near(p1.y, p2.y, 1e-10);
    assert_near(p1.z, p2.z, 1e-10);
}

static void test_pose_twist(void **state)
{
    hda_pose_t a = {{1, 0, 0, 0}, {0, 0, 500}};
    hda_pose_t b = hda_pose_apply_twist(&a, hda_v3(0, 0, 0.1), hda_v3(1, 2, 3));
    hda_vec3_t p = hda_pose_apply(&b, hda_v3(1, 0, 0));
    (void)state;
    assert_near(b.t.x, 1, 1e-15);
    assert_near(b.t.z, 503, 1e-12);
    assert_near(p.x, 1 + cos(0.1), 1e-12);
    assert_near(p.y, 2 + sin(0.1), 1e-12);
}

static void test_solve6_known(void **state)
{
    /* A = M^T M + I with a known x: solve must give x back */
    double M[36], A[36], x[6] = {1, -2, 3, 0.5, -0.25, 4}, b[6], xs[6], L[36];
    int i, j, k;
    (void)state;
    for (i = 0; i < 36; i++) {
        M[i] = sin(1.0 + 7.0 * i) * 3.0;
    }
    for (i = 0; i < 6; i++) {
        for (j = 0; j < 6; j++) {
            double s = (i == j) ? 1.0 : 0.0;
            for (k = 0; k < 6; k++) {
                s += M[k * 6 + i] * M[k * 6 + j];
            }
            A[i * 6 + j] = s;
        }
    }
    for (i = 0; i < 6; i++) {
        b[i] = 0;
        for (j = 0; j < 6; j++) {
            b[i] += A[i * 6 + j] * x[j];
        }
    }
    assert_int_equal(hda_solve6_spd(A, b, xs, 1e-12, L), HDA_OK);
    for (i = 0; i < 6; i++) {
        assert_near(xs[i], x[i], 1e-10);
    }
    /* L L^T == A */
    for (i = 0; i < 6; i++) {
        for (j = 0; j <= i; j++) {
            double s = 0;
            for (k = 0; k < 6; k++) {
                s += L[i * 6 + k] * L[j * 6 + k];
            }
            assert_near(s, A[i * 6 + j], 1e-9 * fabs(A[i * 6 + j]) + 1e-12);
        }
    }
}

static void test_solve6_singular_and_bad(void **state)
{
    double A[36] = {0}, b[6] = {1, 1, 1, 1, 1, 1}, x[6];
    int i;
    (void)state;
    for (i = 0; i < 5; i++) {
        A[i * 6 + i] = 1.0;
    }
    /* rank 5 */
    assert_int_equal(hda_solve6_spd(A, b, x, 1e-12, NULL), HDA_ERR_SINGULAR);
    /* ill-conditioned: cond 1e14 refused at rcond 1e-12 */
    A[35] = 1e-14;
    assert_int_equal(hda_solve6_spd(A, b, x, 1e-12, NULL), HDA_ERR_SINGULAR);
    A[35] = 1e-6;
    assert_int_equal(hda_solve6_spd(A, b, x, 1e-12, NULL), HDA_OK);
    assert_near(x[5], 1e6, 1e-3);
    /* not positive definite */
    A[0] = -1.0;
    assert_int_equal(hda_solve6_spd(A, b, x, 1e-12, NULL), HDA_ERR_SINGULAR);
    A[0] = NAN;
    assert_int_equal(hda_solve6_spd(A, b, x, 1e-12, NULL), HDA_ERR_NOT_FINITE);
    assert_int_equal(hda_solve6_spd(NULL, b, x, 1e-12, NULL), HDA_ERR_NULL);
    assert_int_equal(hda_solve6_spd(A, NULL, x, 1e-12, NULL), HDA_ERR_NULL);
    assert_int_equal(hda_solve6_spd(A, b, NULL, 1e-12, NULL), HDA_ERR_NULL);
    A[0] = 1.0;
    assert_int_equal(hda_solve6_spd(A, b, x, -1.0, NULL), HDA_ERR_RANGE);
}

static void test_eig6(void **state)
{
    /* A = V diag(l) V^T with V a known rotation (Givens products) */
    double l[6] = {5, 0.001, 3, 2, 100, 0.5}, V[36], A[36], ev[6], U[36];
    int i, j, k;
    (void)state;
    for (i = 0; i < 36; i++) {
        V[i] = (i % 7 == 0) ? 1.0 : 0.0;
    }
    for (k = 0; k < 5; k++) {
        double c = cos(0.3 + k), s = sin(0.3 + k);
        for (i = 0; i < 6; i++) {
            double a = V[i * 6 + k], b = V[i * 6 + k + 1];
            V[i * 6 + k] = c * a - s * b;
            V[i * 6 + k + 1] = s * a + c * b;
        }
    }
    for (i = 0; i < 6; i++) {
        for (j = 0; j < 6; j++) {
            double s = 0;
            for (k = 0; k < 6; k++) {
                s += V[i * 6 + k] * l[k] * V[j * 6 + k];
            }
            A[i * 6 + j] = s;
        }
    }
    assert_int_equal(hda_eig6_sym(A, ev, U), HDA_OK);
    {
        double sorted[6] = {0.001, 0.5, 2, 3, 5, 100};
        for (i = 0; i < 6; i++) {
            assert_near(ev[i], sorted[i], 1e-10);
        }
    }
    /* A u_k = l_k u_k */
    for (k = 0; k < 6; k++) {
        for (i = 0; i < 6; i++) {
            double s = 0;
            for (j = 0; j < 6; j++) {
                s += A[i * 6 + j] * U[j * 6 + k];
            }
            assert_near(s, ev[k] * U[i * 6 + k], 1e-9);
        }
    }
    A[3] = INFINITY;
    assert_int_equal(hda_eig6_sym(A, ev, U), HDA_ERR_NOT_FINITE);
    assert_int_equal(hda_eig6_sym(NULL, ev, U), HDA_ERR_NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_vectors),
        cmocka_unit_test(test_quat_rotation_known),
        cmocka_unit_test(test_quat_matrix_round_trip),
        cmocka_unit_test(test_quat_product_is_composition),
        cmocka_unit_test(test_rotvec_round_trip),
        cmocka_unit_test(test_quat_unit_check),
        cmocka_unit_test(test_pose_inverse_compose),
        cmocka_unit_test(test_pose_twist),
        cmocka_unit_test(test_solve6_known),
        cmocka_unit_test(test_solve6_singular_and_bad),
        cmocka_unit_test(test_eig6),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
