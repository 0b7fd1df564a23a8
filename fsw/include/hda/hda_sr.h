/**
 * @file hda_sr.h
 * @brief Multi-frame super-resolution: back-projection of every valid pixel
 *        onto the DEM mesh, confidence map, outlier rejection, PSF estimate
 *        and inverse filter. Equations: docs/algorithms.md.
 */
#ifndef HDA_SR_H
#define HDA_SR_H

#include <stdint.h>
#include "hda/hda_limits.h"
#include "hda/hda_geom.h"
#include "hda/hda_grid.h"
#include "hda/hda_sensor.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Half-width, in DEM cells, of the estimated point spread function kernel. */
#ifndef HDA_PSF_MAX_HALF
#define HDA_PSF_MAX_HALF 24
#endif
/** Reach of the map-quality impulse-response patch in PSF half-widths (at most filter_iters + 1 are needed
 *  exactly), and the patch's largest side, odd (fsw/src/sr/quality.c). */
#ifndef HDA_SR_QUALITY_REACH
#define HDA_SR_QUALITY_REACH 3
#endif
#define HDA_SR_QUALITY_MAX_SIDE (2 * HDA_PSF_MAX_HALF * HDA_SR_QUALITY_REACH + 41)
#if (HDA_PSF_MAX_HALF < 1) || (HDA_PSF_MAX_HALF > 128)
#error "HDA_PSF_MAX_HALF must be in [1, 128]"
#endif
#define HDA_PSF_MAX_SIDE (2 * (HDA_PSF_MAX_HALF) + 1)

/** Radius of the reference rock (a paraboloid cap) whose filtered peak gives the rock gain, m. */
#ifndef HDA_SR_REF_ROCK_RADIUS_M
#define HDA_SR_REF_ROCK_RADIUS_M 0.30
#endif
/** Back-projected DEMs keeping at least this much of the reference rock are not filtered. */
#ifndef HDA_SR_SHARP_GAIN
#define HDA_SR_SHARP_GAIN 0.9
#endif

/** Most separable (rank-one) terms used to apply the PSF. */
#ifndef HDA_PSF_MAX_RANK
#define HDA_PSF_MAX_RANK 4
#endif
#if (HDA_PSF_MAX_RANK < 1) || (HDA_PSF_MAX_RANK > 8)
#error "HDA_PSF_MAX_RANK must be in [1, 8]"
#endif

/** Most rounds of the DEM finish (hda_finish_step): 4 per Van Cittert iteration (at most 64) of the map
 *  and 4 of the rock gain's patch, and 24. */
#define HDA_FINISH_MAX_STEPS (8 * 64 + 24)

/** PSF transfer tail (psf_tail) up to which the convolution runs on the 2 x 2 coarse lattice (0: always exact). */
#ifndef HDA_PSF_COARSE_TAIL
#define HDA_PSF_COARSE_TAIL 0.01
#endif

/* Pixel flags of a frame (the sensor's own knowledge of a pixel). */
#define HDA_PIX_DEAD 0x01u      /**< non-responsive pixel */
#define HDA_PIX_NO_RETURN 0x02u /**< no return this frame */
#define HDA_PIX_SATURATED 0x04u /**< saturated / low SNR: not used */
#define HDA_PIX_BAD_MASK (HDA_PIX_DEAD | HDA_PIX_NO_RETURN | HDA_PIX_SATURATED)

typedef struct hda_sr_cfg {
    uint32_t outlier_min_hits; /**< outlier test only on cells with at least this many hits (>= 1) */
    double outlier_abs_m;      /**< a pixel is an outlier when |z - map| > max(outlier_abs_m, k sigma) */
    double outlier_k_sigma;    /**< k of the test above (> 0) */
    double min_weight;         /**< relative beam weight below which a cell is not hit, (0, 1) */
    double footprint_scale;    /**< footprint half-width in pixels is 0.5 * scale, [0.5, 4] */
    uint32_t filter_iters;     /**< Van Cittert iterations of the inverse filter, 0 = none, <= 64 */
    double filter_gain;        /**< relaxation gain of each iteration, (0, 2) */
    uint32_t filter_min_hits;  /**< cells with fewer hits are not filtered (kept as back-projected) */
    double res_weight_power;   /**< frame weight (A0 / A)^p, A the pixel footprint area: sharper frames count more, [0, 4] */
} hda_sr_cfg_t;

/** Samples of the 1-D kernel correlation table. */
#define HDA_SR_LUT_N 1024

/** Zones of the FPA that share one back-projection kernel (HDA_SR_ZONE_PX; at least one zone). */
#define HDA_SR_ZONE_SIDE_PX ((HDA_SR_ZONE_PX) > 0 ? (HDA_SR_ZONE_PX) : 1)
#define HDA_SR_ZONES \
    (((HDA_FPA_MAX_COLS + HDA_SR_ZONE_SIDE_PX - 1) / HDA_SR_ZONE_SIDE_PX) * \
     ((HDA_FPA_MAX_ROWS + HDA_SR_ZONE_SIDE_PX - 1) / HDA_SR_ZONE_SIDE_PX) * HDA_SR_PHASES * HDA_SR_PHASES)
#define HDA_SR_KERNELS (HDA_SR_ZONES < 65000 ? HDA_SR_ZONES : 65000)

/** Side of the box in which a zone kernel is splatted (hda_sr_kernel_build). */
#define HDA_SR_KBOX (HDA_SR_MAX_FOOTPRINT_CELLS + 8)

/** One row of a zone kernel: nb blocks of four cells from (di, dj0) relative to the centre cell
 *  (roff = di cols + dj0), of which the first n reach its last hit cell; weights kw[woff ..] and hit
 *  increments km[woff ..] (1: hit, 0: not). */
typedef struct hda_sr_krow {
    int32_t di, dj0, roff;
    uint32_t nb, n;
    uint32_t woff;
    uint32_t cells; /**< cells of the row hit */
} hda_sr_krow_t;

/** A zone kernel: krow[row0 .. row0 + nrows - 1]; `cells` cells hit; its blocks span rows
 *  di_lo .. di_hi and columns dj_lo .. dj_hi about the centre cell. */
typedef struct hda_sr_kernel {
    uint32_t row0, nrows, cells;
    int32_t di_lo, di_hi, dj_lo, dj_hi;
    double ext_x, ext_y; /**< half extents of the back-projection square, m */
} hda_sr_kernel_t;

/** Per-map constants of the splat (backproject.c, hda_sr_splat_prepare). */
typedef struct hda_sr_splat_k {
    double hb;    /**< half side of the back-projection square, pixels, with the edge tolerance */
    double k;     /**< 1 / (2 sigma_b^2), sigma_b the beam sigma in pixels */
    double r2;    /**< a^2 + b^2 <= r2  <=>  beam weight >= min_weight */
    int disc;     /**< 1 when the min_weight disc cuts the square (r2 < 2 hb^2) */
} hda_sr_splat_k_t;

/** Work units of a frame's pixel pass: the zone rows of the FPA (pixel rows without zones). */
#define HDA_SR_UNITS ((HDA_FPA_MAX_ROWS + HDA_SR_ZONE_SIDE_PX - 1) / HDA_SR_ZONE_SIDE_PX)

/** One pixel of the current frame after the pixel pass (backproject.c): used when zs != 0. */
typedef struct hda_sr_px {
    int32_t ic, jc;     /**< cell under its point (either may lie outside the grid) */
    int32_t r_lo, r_hi; /**< grid rows its splat can touch (clamped to the grid) */
    float z, zz;        /**< (float)p.z and (float)(p.z^2) */
    uint16_t zs;        /**< 0: not used; a kernel index + 1; HDA_SR_ZONE_EXACT (own footprint) */
    uint16_t pad;
} hda_sr_px_t;

/** Tallies of one work unit of the pixel pass, and its slice of the kernel pool. */
typedef struct hda_sr_unit {
    uint32_t px_flagged, px_no_return, px_off_dem, px_outlier, px_coarse, px_used;
    uint32_t n_krow, krow_end; /**< next free row of its slice of krow[], the slice's end */
    uint32_t n_kw, kw_end;     /**< next free weight of its slice of kw[] / km[], the slice's end */
    double best_d2;                   /**< squared FPA distance of its used pixel nearest (cx, cy) */
    uint32_t best_k;                  /**< that pixel, UINT32_MAX when none */
} hda_sr_unit_t;

/** State of the frame being back-projected, shared by the parts between the passes. */
typedef struct hda_sr_frame {
    hda_mat3_t R;         /**< attitude of the frame's pose */
    hda_vec3_t t;         /**< position of the frame's pose */
    hda_sr_splat_k_t sk;  /**< splat constants */
    double w_frame;       /**< frame weight (A0 / A)^p from the footprint of its most central pixel */
    uint32_t nunits;      /**< work units of the pixel pass */
    uint32_t cells[HDA_MAX_PARTS]; /**< cells updated by each part in the splat pass */
} hda_sr_frame_t;

/** A 1-D PSF factor prepared for the convolution (invfilter.c): its taps, support and parity. */
typedef struct hda_sr_factor {
    float sym[HDA_PSF_MAX_SIDE]; /**< taps, indexed -h..h (the even or odd part when par != 0) */
    int32_t lo, hi, par;         /**< support [lo, hi]; +1 even, -1 odd, 0 general */
} hda_sr_factor_t;

/** A convolution being run in rounds (invfilter.c): its plan, set up by one core. */
typedef struct hda_sr_conv {
    const float *in;  /**< input (NULL: the grid's indicator) */
    float *out;       /**< output */
    float *work;      /**< work space (a scratch array) */
    int32_t rows, cols, h;
    uint32_t coarse;  /**< 1: on the 2 x 2 lattice, interpolated */
    uint32_t split;   /**< 1: the column-interpolated rows in work (rounds over parts), 0: in out, in place */
    int32_t qn, pn, pad, len; /**< the lattice's dimensions (invfilter.c, coarse_dims) */
    hda_sr_factor_t fu[HDA_PSF_MAX_RANK], fv[HDA_PSF_MAX_RANK];
    float we[HDA_PSF_MAX_RANK][HDA_PSF_MAX_HALF + 1], wo[HDA_PSF_MAX_RANK][HDA_PSF_MAX_HALF + 1];
    int32_t elo[HDA_PSF_MAX_RANK], ne[HDA_PSF_MAX_RANK], olo[HDA_PSF_MAX_RANK], no[HDA_PSF_MAX_RANK];
    float wv[HDA_PSF_MAX_RANK][HDA_PSF_MAX_SIDE]; /**< exact path: s_k v_k */
    int32_t ulo[HDA_PSF_MAX_RANK], uhi[HDA_PSF_MAX_RANK], vlo[HDA_PSF_MAX_RANK], vhi[HDA_PSF_MAX_RANK];
} hda_sr_conv_t;

/** The DEM finish being run in rounds over parts (invfilter.c, hda_sr_fin_*). */
typedef struct hda_sr_fin {
    uint32_t op;        /**< the round's operation (invfilter.c) */
    uint32_t phase;     /**< within a convolution: its pass */
    uint32_t next;      /**< the operation after the convolution */
    uint32_t it;        /**< Van Cittert iteration */
    uint32_t nparts;    /**< parts the rounds are split over */
    int32_t status;     /**< the finish's result once op is done */
    uint32_t filter_only; /**< 1: the inverse filter alone (hda_sr_inverse_filter), no rock gain after it */
    hda_sr_conv_t conv; /**< the convolution of the round */
    hda_grid_t pg;      /**< the rock gain's patch */
    uint32_t gain_iters, gain_it; /**< the rock gain's filter iterations, and the current one */
    uint32_t gain_then; /**< after the rock gain: 1 choose filter or copy, 0 done */
    uint32_t count[HDA_MAX_PARTS]; /**< per part: cells with data (first round), in the mask (second) */
} hda_sr_fin_t;

/** Super-resolution accumulators and products (fixed memory, in the context). */
typedef struct hda_sr {
    float acorr_lut[HDA_SR_LUT_N]; /**< 1-D cross-correlation of measurement and back-projection kernels */
    float lut_half;                /**< half-extent of the table (lags), pixels */
    float w[HDA_DEM_MAX_CELLS];         /**< sum of back-projection weights */
    float wz[HDA_DEM_MAX_CELLS];        /**< sum of weight * elevation (L frame: |z| stays small) */
    float wzz[HDA_DEM_MAX_CELLS];       /**< sum of weight * elevation^2 */
    uint16_t hits[HDA_DEM_MAX_CELLS];   /**< confidence: accepted hits (saturating) */
    float dem_raw[HDA_DEM_MAX_CELLS];   /**< back-projected DEM before the inverse filter */
    float dem[HDA_DEM_MAX_CELLS];       /**< DEM after the inverse filter (NaN = no data) */
    float scratch[4][HDA_DEM_MAX_CELLS]; /**< inverse-filter work arrays */
    float psf_u[HDA_PSF_MAX_RANK][HDA_PSF_MAX_SIDE]; /**< separable factors of the PSF: */
    float psf_v[HDA_PSF_MAX_RANK][HDA_PSF_MAX_SIDE]; /**< psf ~ sum_k s_k u_k v_k^T */
    float psf_s[HDA_PSF_MAX_RANK];
    uint32_t psf_rank;                  /**< number of separable terms used */
    double psf_rank_residual;           /**< relative Frobenius residual of the separable form */
    double psf_tail;                    /**< PSF transfer beyond a quarter cycle per cell, relative to 0 */
    uint32_t psf_coarse;                /**< 1: convolutions evaluated on the 2 x 2 lattice, interpolated */
    double psf_acc[HDA_PSF_MAX_SIDE * HDA_PSF_MAX_SIDE]; /**< accumulated PSF (unnormalised) */
    float psf[HDA_PSF_MAX_SIDE * HDA_PSF_MAX_SIDE];      /**< estimated PSF, sums to 1 */
    uint32_t psf_half;                  /**< half-width of psf in cells */
    double psf_frames_weight;           /**< total weight accumulated into psf_acc */
    uint32_t psf_truncated;             /**< frames whose footprint exceeded the PSF kernel */
    double rock_gain;                   /**< peak of the finished DEM's response to the reference rock, (0, 1] */
    hda_sr_fin_t fin;                   /**< the finish in rounds (hda_finish_begin .. end) */
    /** Zone kernels of the current frame (backproject.c): zone -> kernel index + 1, or one of the
     *  HDA_SR_ZONE_* states; the kernels, their rows and their weights (pools reset per frame). */
    uint16_t zone[HDA_SR_ZONES];
    hda_sr_kernel_t kern[HDA_SR_KERNELS];
    hda_sr_krow_t krow[HDA_SR_KERNEL_ROWS];
    float kw[HDA_SR_KERNEL_WEIGHTS];
    uint16_t km[HDA_SR_KERNEL_WEIGHTS];
    uint32_t n_kern, n_krow, n_kw; /**< pool use of hda_sr_kernel_build (the whole pool, one frame) */
    /** The box a zone kernel is splatted into, one per part. */
    float kbox_w[HDA_MAX_PARTS][HDA_SR_KBOX * HDA_SR_KBOX];
    float kbox_wz[HDA_MAX_PARTS][HDA_SR_KBOX * HDA_SR_KBOX];
    float kbox_wzz[HDA_MAX_PARTS][HDA_SR_KBOX * HDA_SR_KBOX];
    uint16_t kbox_hits[HDA_MAX_PARTS][HDA_SR_KBOX * HDA_SR_KBOX];
    hda_sr_frame_t fr;                   /**< the frame being back-projected */
    hda_sr_unit_t unit[HDA_SR_UNITS];    /**< its pixel pass, by work unit */
    hda_sr_px_t px[HDA_FPA_MAX_PIXELS];  /**< its pixels after the pixel pass */
} hda_sr_t;

#ifdef __cplusplus
}
#endif

#endif /* HDA_SR_H */
