/* HAA operating point from a stated detection requirement and the map's own
 * measured quality (PSF, filter, per-cell noise): elevation tolerance, margin
 * and slope tolerance. Pure arithmetic, no state. Equations: docs/algorithms.md,
 * "Operating point from a detection requirement". */
#include <math.h>
#include <string.h>

#include "haa/haa_internal.h"

/** Bisection steps: brackets of at most a few metres halved 60 times are below 1e-17 m. */
#define OP_BISECT 60
/** Largest accepted values of the quality inputs. */
#define OP_MAX_GAIN 2.0
#define OP_MAX_NOISE_GAIN 1.0e6
#define OP_MAX_BIN_M 1.0

/* Standard normal cumulative distribution. */
static double phi(double x)
{
    return 0.5 * erfc(-x / 1.4142135623730950488);
}

/* Quantile z of the standard normal, phi(z) = p, p in (0, 1): bisection on [-40, 40]. */
static double phi_inv(double p)
{
    double lo = -40.0, hi = 40.0;
    int k;
    for (k = 0; k < OP_BISECT; k++) {
        double mid = 0.5 * (lo + hi);
        if (phi(mid) < p) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    return 0.5 * (lo + hi);
}

/* Noise standard deviation of the DEM for histogram bin b (bin centre; the last bin is open-ended and
 * taken at twice its lower edge). */
static double bin_sigma(const hda_haa_mapq_t *q, uint32_t b)
{
    double s = (b + 1u < (uint32_t)HDA_HAA_NOISE_BINS) ? ((double)b + 0.5) * q->noise_bin_m
                                                       : 2.0 * (double)b * q->noise_bin_m;
    return s * sqrt(q->noise_gain);
}

/* Mean over the histogram's cells of the probability that a DEM value of mean mu exceeds h. */
static double p_exceed(const hda_haa_mapq_t *q, double total, double mu, double h)
{
    double acc = 0.0;
    uint32_t b;
    for (b = 0u; b < (uint32_t)HDA_HAA_NOISE_BINS; b++) {
        if (q->noise_hist[b] != 0u) {
            double s = bin_sigma(q, b);
            double pr = (s > 0.0) ? phi((mu - h) / s) : ((mu > h) ? 1.0 : 0.0);
            acc += (double)q->noise_hist[b] * pr;
        }
    }
    return acc / total;
}

static int finite_in(double x, double lo, double hi)
{
    return isfinite(x) && x > lo && x <= hi;
}

/* sum of dj^2 over the footprint disc of radius r on cells of size s (cell units), the same offsets as haa_shape */
static double disc_sxx(double r, double s)
{
    const double r2 = r * r + 1.0e-9;
    int32_t m = (int32_t)floor(r / s + 1.0e-9), di, dj;
    double sxx = 0.0;
    if (m > (int32_t)HDA_HAA_MAX_RADIUS_CELLS) {
        m = (int32_t)HDA_HAA_MAX_RADIUS_CELLS;
    }
    for (di = -m; di <= m; di++) {
        for (dj = -m; dj <= m; dj++) {
            if ((double)(di * di + dj * dj) * s * s <= r2) {
                sxx += (double)(dj * dj);
            }
        }
    }
    return sxx;
}

double hda_haa_ref_height(double h_tol_m, double hd_ratio, double radius_m)
{
    /* H - k H^3 = h_tol, k = 1 / (8 ratio^2 r^2): fixed point H <- h_tol + k H^3 from H = h_tol; it
     * converges (contraction 3 k H^2 < 1) for every rock much smaller than the footprint */
    double k, h = h_tol_m;
    int it;
    if (!isfinite(h_tol_m) || !(h_tol_m > 0.0) || !isfinite(hd_ratio) || !(hd_ratio > 0.0) ||
        !isfinite(radius_m) || !(radius_m > 0.0)) {
        return NAN;
    }
    k = 1.0 / (8.0 * hd_ratio * hd_ratio * radius_m * radius_m);
    for (it = 0; it < 60; it++) {
        h = h_tol_m + k * h * h * h;
    }
    return (isfinite(h) && 3.0 * k * h * h < 1.0) ? h : NAN;
}

int hda_haa_oppoint(const hda_haa_mapq_t *q, double h_ref_m, double hd_ratio, double p_req, double radius_m,
                    double cell_m, double slope_tol_rad, hda_haa_oppoint_t *out)
{
    double total = 0.0, z, hr, rref, lift, mu, lo, hi, h, sig_rms_raw, sig_rms, sxx, var_a, tc, x_f;
    uint32_t b, k, m = 0u;
    int st, k_last_bad;
    if (q == NULL || out == NULL) {
        return HDA_ERR_NULL;
    }
    if (!finite_in(h_ref_m, 0.0, 100.0) || !finite_in(hd_ratio, 0.0, 100.0) || !finite_in(p_req, 0.5, 1.0) ||
        !(p_req < 1.0) || !finite_in(slope_tol_rad, 0.0, 1.5707963267948966) || !(slope_tol_rad < 1.5707963267948966)) {
        return HDA_ERR_HAA_TOL;
    }
    if (!isfinite(cell_m) || !(cell_m > 0.0)) {
        return HDA_ERR_CELL_SIZE;
    }
    st = haa_shape(radius_m, cell_m, NULL, &m, NULL);
    if (st != HDA_OK) {
        return st;
    }
    if (!finite_in(q->ref_gain, 0.0, OP_MAX_GAIN) || !finite_in(q->noise_gain, 0.0, OP_MAX_NOISE_GAIN) ||
        !finite_in(q->psf_peak, 0.0, 1.0) || !finite_in(q->noise_bin_m, 0.0, OP_MAX_BIN_M) ||
        !isfinite(q->noise_ms_m2) || q->noise_ms_m2 < 0.0) {
        return HDA_ERR_HAA_QUALITY;
    }
    for (b = 0u; b < (uint32_t)HDA_HAA_NOISE_BINS; b++) {
        total += (double)q->noise_hist[b];
    }
    for (k = 0u; k < (uint32_t)HDA_HAA_EDGE_N; k++) {
        if (!isfinite(q->edge[k]) || fabs(q->edge[k]) > OP_MAX_GAIN) {
            return HDA_ERR_HAA_QUALITY;
        }
    }
    if (!(total > 0.0)) {
        return HDA_ERR_HAA_QUALITY;
    }
    memset(out, 0, sizeof *out);
    z = phi_inv(p_req);
    /* the reference rock: its feature height (above the plane of its own footprint, which it lifts by its
     * volume pi R^2 H / 2 spread over the footprint) is just h_ref_m, as the criterion measures it; its
     * expected feature height in the DEM is the DEM's peak response minus the same lift (volume is kept) */
    hr = hda_haa_ref_height(h_ref_m, hd_ratio, radius_m);
    if (!isfinite(hr)) {
        return HDA_ERR_HAA_TOL;
    }
    rref = 0.5 * hr / hd_ratio;
    lift = 0.5 * hr * (rref * rref) / (radius_m * radius_m);
    mu = q->ref_gain * hr - lift;
    out->ref_peak_m = mu;
    sig_rms_raw = sqrt(q->noise_ms_m2);
    sig_rms = sig_rms_raw * sqrt(q->noise_gain);
    out->sigma_dem_m = sig_rms;
    {
        /* median of the per-cell noise, for the report */
        double acc = 0.0;
        for (b = 0u; b < (uint32_t)HDA_HAA_NOISE_BINS; b++) {
            acc += (double)q->noise_hist[b];
            if (acc >= 0.5 * total) {
                break;
            }
        }
        out->sigma_dem_p50_m = bin_sigma(q, (b < (uint32_t)HDA_HAA_NOISE_BINS) ? b : (uint32_t)HDA_HAA_NOISE_BINS - 1u);
    }
    /* elevation tolerance: the largest h with mean_c P(mu + e_c > h) >= p_req, e_c ~ N(0, sigma_c^2);
     * P is decreasing in h, so bisection on [mu - 40 sigma_max - 1, mu] */
    lo = mu - 40.0 * bin_sigma(q, (uint32_t)HDA_HAA_NOISE_BINS - 1u) - 1.0;
    hi = mu;
    if (p_exceed(q, total, mu, lo) < p_req) {
        h = lo; /* even the lowest bracket misses: the last bin alone holds more than 1 - p_req */
    } else {
        for (k = 0u; k < OP_BISECT; k++) {
            double mid = 0.5 * (lo + hi);
            if (p_exceed(q, total, mu, mid) >= p_req) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        h = lo;
    }
    out->met = 1u;
    if (!(h >= HDA_HAA_H_TOL_FLOOR_M)) {
        h = HDA_HAA_H_TOL_FLOOR_M;
        out->met = 0u;
    }
    out->h_tol_m = h;
    out->p_detect = p_exceed(q, total, mu, h);
    if (out->p_detect < p_req) {
        out->met = 0u;
    }
    /* margin: a hazard step just h_ref_m high is flagged with probability p_req at the k-th cell inside its
     * edge when h_ref_m E(k) - z sigma >= h_tol; the margin is the distance from the first object cell to the
     * first cell from which on every sample is flagged (linear between samples) */
    k_last_bad = -1;
    for (k = 0u; k < (uint32_t)HDA_HAA_EDGE_N; k++) {
        if (h_ref_m * q->edge[k] - z * sig_rms < h) {
            k_last_bad = (int)k;
        }
    }
    if (k_last_bad < 0) {
        x_f = 0.0;
    } else if (k_last_bad + 1 >= (int)HDA_HAA_EDGE_N) {
        x_f = (double)HDA_HAA_EDGE_N; /* never reliably flagged within the samples */
        out->met = 0u;
    } else {
        double e0 = h_ref_m * q->edge[k_last_bad] - z * sig_rms - h;
        double e1 = h_ref_m * q->edge[k_last_bad + 1] - z * sig_rms - h;
        double t = (e1 > e0) ? (-e0 / (e1 - e0)) : 1.0;
        x_f = (double)k_last_bad + ((t < 0.0) ? 0.0 : ((t > 1.0) ? 1.0 : t));
    }
    out->margin_m = x_f * cell_m;
    /* slope: the plane gradient's error along one axis, var = (sum_k cov(k)) / sum x^2 with
     * sum_k cov(k) = sigma_raw^2 / psf_peak (the filter keeps the mean), lowered by z sigma projected
     * through atan at the tolerance */
    sxx = disc_sxx(radius_m, cell_m) * cell_m * cell_m;
    var_a = (sxx > 0.0) ? (q->noise_ms_m2 / q->psf_peak) / sxx : 0.0;
    tc = cos(slope_tol_rad);
    out->sigma_slope_rad = sqrt(var_a) * tc * tc;
    out->slope_tol_rad = slope_tol_rad - z * out->sigma_slope_rad;
    if (!(out->slope_tol_rad >= HDA_HAA_SLOPE_TOL_FLOOR_RAD)) {
        out->slope_tol_rad = HDA_HAA_SLOPE_TOL_FLOOR_RAD;
        out->met = 0u;
    }
    return HDA_OK;
}
