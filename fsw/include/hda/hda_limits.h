/**
 * @file hda_limits.h
 * @brief Compile-time capacities of the hda flight library.
 *
 * Every array in the context is sized by these macros. Each can be overridden
 * with -D on the compiler command line; the defaults are the ground/host
 * configuration. A flight build chooses smaller values to fit its memory; the
 * size of the context, sizeof(hda_ctx_t), is then the whole memory budget.
 */
#ifndef HDA_LIMITS_H
#define HDA_LIMITS_H

/** Maximum FPA columns (pixels across). */
#ifndef HDA_FPA_MAX_COLS
#define HDA_FPA_MAX_COLS 256
#endif
/** Maximum FPA rows. */
#ifndef HDA_FPA_MAX_ROWS
#define HDA_FPA_MAX_ROWS 256
#endif
/** Maximum DEM columns. */
#ifndef HDA_DEM_MAX_COLS
#define HDA_DEM_MAX_COLS 1024
#endif
/** Maximum DEM rows. */
#ifndef HDA_DEM_MAX_ROWS
#define HDA_DEM_MAX_ROWS 1024
#endif
/** Maximum number of landing sites returned by the HAA. */
#ifndef HDA_MAX_SITES
#define HDA_MAX_SITES 16
#endif
/** Maximum footprint radius of the HAA, in cells. */
#ifndef HDA_HAA_MAX_RADIUS_CELLS
#define HDA_HAA_MAX_RADIUS_CELLS 64
#endif
/** Maximum DEM cells one pixel footprint may cover in back-projection (per side). */
#ifndef HDA_SR_MAX_FOOTPRINT_CELLS
#define HDA_SR_MAX_FOOTPRINT_CELLS 48
#endif
/** Side, in pixels, of the FPA zones that share one back-projection kernel within a frame
 *  (backproject.c: zone kernels); 0: every pixel takes its own footprint (the exact splat). */
#ifndef HDA_SR_ZONE_PX
#define HDA_SR_ZONE_PX 16
#endif
/** Sub-cell phases per axis of a zone kernel: a pixel's point moves to the nearest of P x P points
 *  of its cell (1, 2 or 4). */
#ifndef HDA_SR_PHASES
#define HDA_SR_PHASES 2
#endif
/** Zone-kernel pool of one frame: kernels, kernel rows, weights. A zone that finds the pool full
 *  splats its pixels exactly, each with its own footprint. */
#ifndef HDA_SR_KERNEL_ROWS
#define HDA_SR_KERNEL_ROWS 16384
#endif
#ifndef HDA_SR_KERNEL_WEIGHTS
#define HDA_SR_KERNEL_WEIGHTS 262144
#endif
/** Maximum Gauss-Newton iterations per pyramid level of the registration. */
/** Most parts (cores) one frame's data-parallel stages may be split over (hda_push_begin, hda_push_work);
 *  a GR740 has 4 cores, an HPSC 8. */
#ifndef HDA_MAX_PARTS
#define HDA_MAX_PARTS 8
#endif
/** DEM rows per stripe of the back-projection's cell updates: stripe s belongs to part s mod nparts. */
#ifndef HDA_SR_STRIPE_ROWS
#define HDA_SR_STRIPE_ROWS 32
#endif

#ifndef HDA_REG_MAX_ITER
#define HDA_REG_MAX_ITER 20
#endif
/** Maximum pyramid levels of the registration. */
#ifndef HDA_REG_MAX_LEVELS
#define HDA_REG_MAX_LEVELS 4
#endif

#define HDA_FPA_MAX_PIXELS ((HDA_FPA_MAX_COLS) * (HDA_FPA_MAX_ROWS))
#define HDA_DEM_MAX_CELLS ((HDA_DEM_MAX_COLS) * (HDA_DEM_MAX_ROWS))

/* Compile-time checks: the capacities must be positive and the products must
 * fit the 32-bit indices used throughout the library. */
#if (HDA_FPA_MAX_COLS < 2) || (HDA_FPA_MAX_ROWS < 2) || (HDA_FPA_MAX_COLS > 4096) || (HDA_FPA_MAX_ROWS > 4096)
#error "HDA_FPA_MAX_COLS/ROWS must be in [2, 4096]"
#endif
#if (HDA_DEM_MAX_COLS < 8) || (HDA_DEM_MAX_ROWS < 8) || (HDA_DEM_MAX_COLS > 8192) || (HDA_DEM_MAX_ROWS > 8192)
#error "HDA_DEM_MAX_COLS/ROWS must be in [8, 8192]"
#endif
#if (HDA_MAX_SITES < 1) || (HDA_MAX_SITES > 256)
#error "HDA_MAX_SITES must be in [1, 256]"
#endif
#if (HDA_HAA_MAX_RADIUS_CELLS < 1) || (HDA_HAA_MAX_RADIUS_CELLS > 1024)
#error "HDA_HAA_MAX_RADIUS_CELLS must be in [1, 1024]"
#endif
#if (HDA_SR_MAX_FOOTPRINT_CELLS < 2) || (HDA_SR_MAX_FOOTPRINT_CELLS > 256)
#error "HDA_SR_MAX_FOOTPRINT_CELLS must be in [2, 256]"
#endif
#if (HDA_SR_PHASES != 1) && (HDA_SR_PHASES != 2) && (HDA_SR_PHASES != 4)
#error "HDA_SR_PHASES must be 1, 2 or 4"
#endif
#if (HDA_SR_ZONE_PX < 0) || (HDA_SR_ZONE_PX > 64) || (HDA_SR_KERNEL_ROWS < 64) || (HDA_SR_KERNEL_ROWS > 65536) || \
    (HDA_SR_KERNEL_WEIGHTS < 1024) || (HDA_SR_KERNEL_WEIGHTS > 16777216)
#error "HDA_SR_ZONE_PX must be in [0, 64], HDA_SR_KERNEL_ROWS in [64, 65536], HDA_SR_KERNEL_WEIGHTS in [1024, 2^24]"
#endif
#if (HDA_MAX_PARTS < 1) || (HDA_MAX_PARTS > 64) || (HDA_SR_STRIPE_ROWS < 1) || (HDA_SR_STRIPE_ROWS > 4096)
#error "HDA_MAX_PARTS must be in [1, 64], HDA_SR_STRIPE_ROWS in [1, 4096]"
#endif
#if (HDA_REG_MAX_ITER < 1) || (HDA_REG_MAX_ITER > 100) || (HDA_REG_MAX_LEVELS < 1) || (HDA_REG_MAX_LEVELS > 8)
#error "HDA_REG_MAX_ITER must be in [1,100] and HDA_REG_MAX_LEVELS in [1,8]"
#endif

#endif /* HDA_LIMITS_H */
