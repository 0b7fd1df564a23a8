/**
 * @file hda_haa.h
 * @brief Hazard avoidance algorithm (HAA): reference planes, height and slope
 *        thresholds over circular lander footprints, classification map and
 *        ranked landing sites. Criteria: docs/algorithms.md, design brief s.4.
 *
 * INTERFACE CONTRACT (owned by the HAA module; hda.c calls hda_haa_run):
 *  - dem: rows*cols floats, row-major as hda_grid.h, NaN = no data;
 *  - hits: rows*cols confidence counts (accepted hits), NULL = full confidence;
 *  - class_map: rows*cols bitmask of HDA_CLASS_*; 0 = clear;
 *  - safe_map: rows*cols, HDA_SAFE_YES / HDA_SAFE_NO / HDA_SAFE_NA.
 */
#ifndef HDA_HAA_H
#define HDA_HAA_H

#include <stddef.h>
#include <stdint.h>
#include "hda/hda_limits.h"
#include "hda/hda_geom.h"
#include "hda/hda_grid.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Classification map bits (a cell may carry several). */
#define HDA_CLASS_CLEAR 0x00u
#define HDA_CLASS_ROCK 0x01u    /**< feature height above +h_tol */
#define HDA_CLASS_HOLE 0x02u    /**< feature height below -h_tol */
#define HDA_CLASS_SLOPE 0x04u   /**< footprint centred on the cell steeper than tolerance */
#define HDA_CLASS_LOWCONF 0x08u /**< confidence below the requirement, or no data */
#define HDA_CLASS_OUTSIDE 0x10u /**< no full footprint fits centred on the cell */

/* Safe-centre map values. */
#define HDA_SAFE_NO 0u    /**< footprint centred here fits but is not safe */
#define HDA_SAFE_YES 1u   /**< footprint centred here is safe */
#define HDA_SAFE_NA 255u  /**< not evaluated: footprint does not fit, or off the step lattice */

typedef struct hda_haa_params {
    double radius_m;        /**< safe-area (footprint) radius, m (default 1.5) */
    double h_tol_m;         /**< elevation tolerance, m (default 0.30) */
    double slope_tol_rad;   /**< slope tolerance, rad (default 10 deg) */
    uint32_t c_req;         /**< required confidence, accepted hits per cell (default 1) */
    uint32_t step;          /**< centre step, nodes (1 = every node) */
    double margin_m;        /**< safety margin grown around hazard cells, m (>= 0) */
    hda_vec3_t vehicle_pos; /**< vehicle (sensor) position in L, m */
    hda_quat_t vehicle_att; /**< sensor attitude in L; the aim point is where its +z axis meets z = 0 */
    double divert_max_m;    /**< divert limit from the aim point, m (> 0) */
    double w_rough;         /**< score weight of roughness (>= 0) */
    double w_slope;         /**< score weight of slope (>= 0) */
    double w_margin;        /**< score weight of safe neighbours (>= 0) */
    double w_divert;        /**< score weight of divert distance (>= 0) */
    uint32_t n_sites;       /**< number of sites wanted, 1..HDA_MAX_SITES */
    uint32_t h_tol_psf;     /**< operating point of hda_run_haa (docs/algorithms.md): 0 h_tol, margin and
                                 slope tolerance as given; 1 h_tol scaled by the DEM's rock gain
                                 (PSF-compensated threshold); 2 (HDA_HAA_OP_REQUIREMENT) tolerance,
                                 margin and slope tolerance derived onboard from the design-reference
                                 hazard (a rock h_tol_m high, HDA_HAA_REF_HD_RATIO) and the map's own PSF
                                 and per-cell noise, so that the hazard is flagged with probability
                                 HDA_HAA_DETECT_PROB; margin_m is then added to the derived margin */
    double clear_m;         /**< clearance required of a site (docs/algorithms.md, HAA step 5): no node that the
                                 map classifies unsafe (safe map HDA_SAFE_NO) lies closer than clear_m to its
                                 centre; 0 = none required; [0, HDA_HAA_MAX_RADIUS_CELLS cells]
                                 (default HDA_HAA_CLEAR_DEFAULT_M) */
} hda_haa_params_t;

/* ---------------------------------------------------------- site clearance
 * The requirement (issue 15): the chosen site keeps at least HDA_HAA_CLEAR_REQ_M between its
 * centre and the nearest unsafe footprint centre. The map's positions carry an error against the
 * terrain (the relative registration error; the absolute anchor error moves map and site together),
 * allowed for by HDA_HAA_CLEAR_POS_M: 0.1 px of registration error (issue 15's bound for terrain
 * family B) on the ground pixel of the lunar descents (0.80-0.82 m at their start), 0.08 m, rounded up. */
#define HDA_HAA_CLEAR_REQ_M 0.5
#define HDA_HAA_CLEAR_POS_M 0.1
#define HDA_HAA_CLEAR_DEFAULT_M (HDA_HAA_CLEAR_REQ_M + HDA_HAA_CLEAR_POS_M)

/** h_tol_psf value of the requirement-derived operating point. */
#define HDA_HAA_OP_REQUIREMENT 2u

typedef struct hda_haa_site {
    double x, y, z;        /**< footprint centre in L, m */
    uint32_t row, col;     /**< its DEM node */
    double slope_rad;      /**< footprint plane slope */
    double roughness_m;    /**< RMS residual of the cells about the footprint plane */
    uint32_t margin;       /**< number of safe neighbouring footprints */
    double confidence;     /**< mean hits over the footprint */
    double divert_m;       /**< distance from the aim point */
    double score;          /**< ranking score, lower is better */
    double clearance_m;    /**< distance from the centre to the nearest node centre the map classifies unsafe
                                (HDA_SAFE_NO), m, searched within clear_m + radius_m: that radius when none
                                lies within it (the clearance is at least that) */
} hda_haa_site_t;

typedef struct hda_haa_result {
    uint32_t n_sites;                      /**< sites returned, <= n_sites asked */
    hda_haa_site_t sites[HDA_MAX_SITES];   /**< best first */
    double aim_x, aim_y;                   /**< aim point used, m */
    uint32_t n_evaluated;                  /**< footprints evaluated */
    uint32_t n_safe;                       /**< safe footprints */
    uint32_t n_candidates;                 /**< safe footprints within the divert limit */
    uint32_t n_rock, n_hole, n_slope, n_lowconf, n_outside; /**< cells with each label */
    double h_tol_used_m;                   /**< elevation tolerance applied (h_tol, or h_tol x rock gain) */
    double margin_used_m;                  /**< safety margin applied, m */
    double slope_tol_used_rad;             /**< slope tolerance applied, rad */
    /* requirement-derived operating point (h_tol_psf 2; zero otherwise): */
    double p_detect;                       /**< predicted probability that the reference hazard is flagged */
    double ref_peak_m;                     /**< expected feature height of the reference hazard in the DEM, m */
    double sigma_dem_m;                    /**< RMS over the cells of the DEM's noise standard deviation, m */
    double sigma_dem_p50_m;                /**< its median over the cells, m */
    double sigma_slope_rad;                /**< standard deviation of a footprint's slope estimate, rad */
    uint32_t op_met;                       /**< 1: the stated probability is reached; 0: not reachable on this map */
} hda_haa_result_t;

/* ---------------------------------------------------------- operating point
 * The requirement (docs/algorithms.md, "Operating point from a detection
 * requirement"): the design-reference hazard is a rock as high as the elevation
 * tolerance h_tol_m of the criteria, a paraboloid cap with height / diameter
 * HDA_HAA_REF_HD_RATIO; it must be flagged with probability HDA_HAA_DETECT_PROB. */
#ifndef HDA_HAA_REF_HD_RATIO
#define HDA_HAA_REF_HD_RATIO 0.65
#endif
#ifndef HDA_HAA_DETECT_PROB
#define HDA_HAA_DETECT_PROB 0.999
#endif
/** Bins of the per-cell noise histogram and their width, m (the last bin holds everything above). */
#ifndef HDA_HAA_NOISE_BINS
#define HDA_HAA_NOISE_BINS 1024
#endif
#ifndef HDA_HAA_NOISE_BIN_M
#define HDA_HAA_NOISE_BIN_M 0.0001
#endif
/** Samples of the step response into the object (cells from the edge). */
#ifndef HDA_HAA_EDGE_N
#define HDA_HAA_EDGE_N 64
#endif
/** Smallest elevation tolerance and slope tolerance applied when the requirement cannot be met. */
#define HDA_HAA_H_TOL_FLOOR_M 0.01
#define HDA_HAA_SLOPE_TOL_FLOOR_RAD 0.01
#if (HDA_HAA_NOISE_BINS < 2) || (HDA_HAA_NOISE_BINS > 65536) || (HDA_HAA_EDGE_N < 2) || (HDA_HAA_EDGE_N > 1024)
#error "HDA_HAA_NOISE_BINS in [2, 65536], HDA_HAA_EDGE_N in [2, 1024]"
#endif

/** The map's measured quality, as the operating point needs it (filled by the SR stage). */
typedef struct hda_haa_mapq {
    double ref_gain;          /**< expected DEM peak of the reference hazard per metre of its height, (0, 2] */
    double noise_gain;        /**< variance gain of the inverse filter for the map's noise (1: not filtered) */
    double psf_peak;          /**< central value of the unit-sum PSF, (0, 1] (noise correlation area = 1 / it) */
    double noise_bin_m;       /**< width of a histogram bin, m */
    uint32_t noise_hist[HDA_HAA_NOISE_BINS]; /**< cells by standard error of the raw cell mean */
    double noise_ms_m2;       /**< mean over the histogram's cells of that standard error squared, m^2 */
    double edge[HDA_HAA_EDGE_N]; /**< DEM response at the k-th cell inside a unit step (worst direction) */
} hda_haa_mapq_t;

/** Hit-count classes of the measured noise histograms (hda_haa_mapm_t): cells with h hits, 2 <= h <
 *  HDA_HAA_NOISE_HCLASSES + 1, each have their own; the last holds every count from there up. A c_req above
 *  that is served by a pass over the map at hda_run_haa. */
#ifndef HDA_HAA_NOISE_HCLASSES
#define HDA_HAA_NOISE_HCLASSES 15
#endif
#if (HDA_HAA_NOISE_HCLASSES < 1) || (HDA_HAA_NOISE_HCLASSES > 256)
#error "HDA_HAA_NOISE_HCLASSES in [1, 256]"
#endif
/** Operating point derived from a requirement and a map's quality. */
typedef struct hda_haa_oppoint {
    double h_tol_m;           /**< elevation tolerance to apply */
    double margin_m;          /**< margin to apply */
    double slope_tol_rad;     /**< slope tolerance to apply */
    double p_detect;          /**< probability that the reference hazard reaches h_tol_m (mean over the cells) */
    double ref_peak_m;        /**< expected feature height of the reference hazard in the DEM */
    double sigma_dem_m;       /**< RMS of the DEM noise standard deviation over the cells */
    double sigma_dem_p50_m;   /**< its median over the cells */
    double sigma_slope_rad;   /**< standard deviation of a footprint's slope */
    uint32_t met;             /**< 1 when p_detect >= the required probability and the tolerances are above their floors */
} hda_haa_oppoint_t;

/**
 * Height H of the design-reference rock (paraboloid cap, height / diameter hd_ratio) whose feature height
 * above the least-squares plane of its own footprint of radius radius_m is h_tol_m: H - H R^2 / (2 r^2) =
 * h_tol_m, R = H / (2 hd_ratio). NaN for invalid arguments or a rock too large for its footprint.
 */
double hda_haa_ref_height(double h_tol_m, double hd_ratio, double radius_m);

/**
 * Operating point at which a reference rock of feature height h_ref_m (hda_haa_ref_height) (paraboloid cap, height / diameter hd_ratio) is
 * flagged with probability p_req on a map of quality q, for footprints of radius_m on cells of cell_m and
 * the criterion's slope tolerance slope_tol_rad. Pure; equations in docs/algorithms.md.
 * HDA_OK (out filled; out->met says whether the requirement is reachable), HDA_ERR_NULL, HDA_ERR_HAA_TOL
 * (h_ref_m, hd_ratio, p_req or slope_tol_rad invalid), HDA_ERR_HAA_RADIUS, HDA_ERR_CELL_SIZE,
 * HDA_ERR_HAA_QUALITY (q not finite, out of range, or no cell in its histogram).
 */
int hda_haa_oppoint(const hda_haa_mapq_t *q, double h_ref_m, double hd_ratio, double p_req, double radius_m,
                    double cell_m, double slope_tol_rad, hda_haa_oppoint_t *out);

/* ------------------------------------------------------------------ workspace
 * Fixed memory of the HAA (docs/algorithms.md, "HAA"). The caller owns it;
 * its contents between calls are scratch. At the 1024 x 1024 default with a
 * 64-cell maximum radius it is about 14.4 MiB (hda_haa_work_size()). */

/** Rows of the footprint span: 2 * max radius + 1. */
#define HDA_HAA_SPAN (2 * (HDA_HAA_MAX_RADIUS_CELLS) + 1)
/** Stride of a ring row (one leading zero of the prefix sums; padding read by the last block). */
#define HDA_HAA_PCOLS ((HDA_DEM_MAX_COLS) + 9)
/** Row prefix sums of the validity moments kept for the footprint rows (bands with no data). */
#define HDA_HAA_N_PREFIX 3
/** Quantised fields per ring row: prefix sums of Z, J Z, Z^2 (modulo 2^32). */
#define HDA_HAA_N_QFIELD 3
/** Per-centre-row integer moments: Sz, Syz, sum J z, Szz (modulo 2^32). */
#define HDA_HAA_N_QACC 4
/** Per-centre-row geometric moments (bands with no data). */
#define HDA_HAA_N_ACC 6
/** Side of the square blocks of cells (and of nodes) whose height ranges set the quantum. */
#define HDA_HAA_BLK 16
#define HDA_HAA_BROWS (((HDA_DEM_MAX_ROWS) + (HDA_HAA_BLK)-1) / (HDA_HAA_BLK))
/** Columns of a block of a lattice row in the ranking (its least candidate bound is kept per block). */
#define HDA_HAA_RBLK 32
#define HDA_HAA_RBCOLS (((HDA_DEM_MAX_COLS) + (HDA_HAA_RBLK)-1) / (HDA_HAA_RBLK))
#define HDA_HAA_BCOLS (((HDA_DEM_MAX_COLS) + (HDA_HAA_BLK)-1) / (HDA_HAA_BLK))

typedef struct hda_haa_work {
    /* footprint shape of the current run */
    int32_t half[HDA_HAA_SPAN];   /**< half-width w(di) of disk row di = k - m */
    uint32_t m;                   /**< max |di| of the footprint offsets */
    uint32_t n_fp;                /**< number of footprint offsets */
    uint32_t t2_fp;               /**< largest di^2 + dj^2 inside the footprint */
    uint32_t t2_haz;              /**< the same for the hazard test (radius + margin) */
    double sxx_full, syy_full;    /**< sum dj^2, sum di^2 over the full footprint */
    double zref;                  /**< mean of the finite DEM cells (subtracted in the exact sums) */
    /* quantised heights Z = round((z - zq) / q), q = 2^-k (docs/algorithms.md) */
    double zq;                    /**< reference of the quantised heights, m */
    double q;                     /**< quantum, m */
    double q_inv;                 /**< 1 / q */
    uint32_t any_miss;            /**< the DEM has no-data cells */
    uint32_t mode;                /**< 0: certified fast path; 1: every plane exact (reference; set per run) */
    uint32_t n_exact_plane;       /**< nodes whose plane was computed exactly (diagnostic) */
    uint32_t n_exact_rank;        /**< candidate scores computed exactly (diagnostic) */
    uint32_t n_clear_rej;         /**< candidates a pick passed over for want of clearance (diagnostic) */
    /* ring of the footprint rows: quantised fields (unsigned, wrapping) and,
     * for bands with no data, the row prefix sums of valid, valid j, valid j^2 (modulo 2^32) */
    uint32_t qz[HDA_HAA_SPAN][HDA_HAA_N_QFIELD][HDA_HAA_PCOLS];
    uint32_t pre[HDA_HAA_N_PREFIX][HDA_HAA_SPAN][HDA_HAA_PCOLS];
    /* moments of the centre row being processed, and its planes */
    uint32_t qacc[HDA_HAA_N_QACC][HDA_HAA_PCOLS];
    uint32_t acc[HDA_HAA_N_ACC][HDA_DEM_MAX_COLS];
    double rc0[HDA_DEM_MAX_COLS], rc1[HDA_DEM_MAX_COLS], rc2[HDA_DEM_MAX_COLS];
    double rerr[HDA_DEM_MAX_COLS];       /**< bound of the plane error at the centre, m */
    double rerr_b[HDA_DEM_MAX_COLS];     /**< the same anywhere within m cells of the centre */
    uint8_t rvalid[HDA_DEM_MAX_COLS];    /**< bit 0 plane valid, bit 1 plane exact */
    uint32_t miss[HDA_DEM_MAX_ROWS];     /**< no-data cells per DEM row */
    float row_lo[HDA_DEM_MAX_ROWS], row_hi[HDA_DEM_MAX_ROWS]; /**< finite height range per DEM row */
    /* height range of each block of cells, then of the cells any footprint of a
     * node block can reach; whether those footprints fit the integer sums */
    float blk_lo[HDA_HAA_BROWS][HDA_HAA_BCOLS], blk_hi[HDA_HAA_BROWS][HDA_HAA_BCOLS];
    float nbk_lo[HDA_HAA_BROWS][HDA_HAA_BCOLS], nbk_hi[HDA_HAA_BROWS][HDA_HAA_BCOLS];
    uint8_t blk_fast[HDA_HAA_BROWS][HDA_HAA_BCOLS]; /**< bit 0 full-data nodes, bit 1 any node */
    /* per node */
    float lb_rough[HDA_DEM_MAX_CELLS];   /**< flat nodes: roughness bound, m, or the bits of the residue
                                              (Szz - R) mod 2^32; candidates: score bound */
    float lb_grad[HDA_DEM_MAX_CELLS];    /**< flat nodes: |gradient| bound, m/m, or Sxz^2 + Syz^2 */
    double rb_kg, rb_eg, rb_e;           /**< constants of the bounds from the residue and S2 */
    uint16_t dcol[HDA_DEM_MAX_CELLS];    /**< distance transform: rows to the nearest hazard */
    uint8_t flag[HDA_DEM_MAX_CELLS];     /**< HAA-internal node flags */
    /* coverage, ranking */
    int32_t cover_d[HDA_DEM_MAX_COLS + 1]; /**< coverage of a lattice row: interval starts minus ends */
    int16_t cover_h[HDA_DEM_MAX_COLS + 16];  /**< coverage half-widths of the columns of a lattice row */
    int16_t cover_f[HDA_DEM_MAX_COLS + 16];  /**< their running max of u + 1 + hw from the left */
    int16_t cover_b[HDA_DEM_MAX_COLS + 16];  /**< and of cols + 1 - u + hw from the right */
    int32_t cover_hw[HDA_DEM_MAX_ROWS + 1]; /**< coverage half-width per column distance */
    double row_best[HDA_DEM_MAX_ROWS];
    int32_t row_best_j[HDA_DEM_MAX_ROWS];
    float rb_best[HDA_DEM_MAX_ROWS][HDA_HAA_RBCOLS]; /**< least candidate bound of each block of a lattice row */
    int16_t rb_j[HDA_DEM_MAX_ROWS][HDA_HAA_RBCOLS];  /**< its column; -1: no candidate in the block */
    int32_t row_tree[2 * (HDA_DEM_MAX_ROWS)];        /**< tournament tree of the rows by least bound (rank.c) */
    uint8_t row_eval[HDA_DEM_MAX_ROWS];  /**< the row holds candidates evaluated in the current pick */
    uint8_t row_mg[HDA_DEM_MAX_COLS + 16]; /**< safe neighbours of the nodes of a lattice row */
} hda_haa_work_t;

/** Defaults: 1.5 m radius, 0.30 m, 10 deg, c_req 1, step 1, no margin, ... */
void hda_haa_params_default(hda_haa_params_t *p);

/** Validate params against a grid: HDA_OK or the specific HDA_ERR_HAA_* code. */
int hda_haa_check_params(const hda_haa_params_t *p, const hda_grid_t *g);

/** Run the five steps. See the contract above. */
int hda_haa_run(hda_haa_work_t *w, const hda_grid_t *g, const float *dem, const uint16_t *hits,
                const hda_haa_params_t *p, uint8_t *class_map, uint8_t *safe_map, hda_haa_result_t *res);

/** sizeof(hda_haa_work_t), for bindings that allocate the workspace themselves. */
size_t hda_haa_work_size(void);

/** sizeof of the interface structs, for bindings to verify their mirrors:
 *  0 hda_grid_t, 1 hda_haa_params_t, 2 hda_haa_site_t, 3 hda_haa_result_t; else 0. */
size_t hda_haa_struct_size(uint32_t which);

#ifdef __cplusplus
}
#endif

#endif /* HDA_HAA_H */
