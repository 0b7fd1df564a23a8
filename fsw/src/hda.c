/* Public frame-by-frame API: argument checks and life cycle over the stages. */
#include <math.h>
#include <string.h>

#include "hda/hda.h"
#include "sr/quality.h"
#include "sr/reg.h"
#include "sr/sr.h"

void hda_config_default(hda_config_t *cfg)
{
    if (cfg == NULL) {
        return;
    }
    memset(cfg, 0, sizeof *cfg);
    cfg->sensor.cols = 128u;
    cfg->sensor.rows = 128u;
    cfg->sensor.f = 64.0 / tan(0.5 * 8.0 * 3.14159265358979323846 / 180.0);
    cfg->sensor.cx = 63.5;
    cfg->sensor.cy = 63.5;
    cfg->sensor.range_min = 1.0;
    cfg->sensor.range_max = 3000.0;
    cfg->sensor.beam_sigma_px = 0.4;
    cfg->grid.x0 = -35.84;
    cfg->grid.y0 = -35.84;
    cfg->grid.cell = 0.07;
    cfg->grid.rows = 1024u;
    cfg->grid.cols = 1024u;
    cfg->sr.outlier_min_hits = 3u;
    cfg->sr.outlier_abs_m = 1.0;
    cfg->sr.outlier_k_sigma = 5.0;
    cfg->sr.min_weight = 0.05;
    cfg->sr.footprint_scale = 1.0;
    cfg->sr.filter_iters = 6u;
    cfg->sr.filter_gain = 1.0;
    cfg->sr.filter_min_hits = 1u;
    cfg->sr.res_weight_power = 2.0;
    cfg->reg.enable = 1u;
    cfg->reg.anchor_frames = 1u;
    cfg->reg.min_hits = 1u;
    cfg->reg.levels = 3u;
    cfg->reg.max_iter = 20u;
    cfg->reg.pixel_stride = 1u;
    cfg->reg.tol_rot_rad = 1.0e-5;
    cfg->reg.tol_trans_m = 0.01;
    cfg->reg.huber_k_m = 0.10;
    cfg->reg.degeneracy_ratio = 1.0e-6;
    cfg->reg.max_correction_m = 10.0;
    cfg->reg.max_correction_rad = 0.05;
    cfg->reg.min_inlier_frac = 0.5;
    cfg->reg.pred_rw_m = 0.1;
    cfg->reg.pred_rw_rad = 3.5e-4;
    cfg->reg.noise_sigma_m = 0.05;
}

/*
 * Memory by phase (docs/architecture.md): the registration's work memory (templates, samples) is
 * needed only while frames are accumulated, the inverse filter's work arrays only from
 * hda_finish_dem on, after which no frame is accepted (HDA_ERR_STATE). The two overlay each other
 * in hda_sr_t.scratch. hda_reg_work_t holds members of 4-byte alignment at most.
 */
typedef char hda_reg_work_fits_scratch[(sizeof(hda_reg_work_t) <= sizeof(((hda_sr_t *)0)->scratch)) ? 1 : -1];

static hda_reg_work_t *reg_work(hda_ctx_t *ctx)
{
    return (hda_reg_work_t *)(void *)ctx->sr.scratch;
}

static hda_reg_env_t reg_env(const hda_ctx_t *ctx)
{
    hda_reg_env_t e;
    e.cfg = &ctx->cfg.reg;
    e.sensor = &ctx->sensor;
    e.map.grid = &ctx->cfg.grid;
    e.map.w = ctx->sr.w;
    e.map.wz = ctx->sr.wz;
    e.map.hits = ctx->sr.hits;
    e.frames = ctx->frames;
    e.last_time_s = ctx->last_time_s;
    e.finest_only = 0u;
    return e;
}

static int ctx_ok(const hda_ctx_t *ctx)
{
    return ctx != NULL && ctx->magic == HDA_CTX_MAGIC;
}

static void clear_map(hda_ctx_t *ctx)
{
    size_t n = (size_t)ctx->cfg.grid.rows * ctx->cfg.grid.cols;
    hda_sr_clear(&ctx->sr, &ctx->cfg.grid);
    hda_reg_clear(&ctx->reg);
    memset(ctx->class_map, 0, n);
    memset(ctx->safe_map, HDA_SAFE_NA, n);
    memset(&ctx->haa_result, 0, sizeof ctx->haa_result);
    ctx->mapm.valid = 0u;
    ctx->anchor.kept = 0u;
    memset(&ctx->reanchor, 0, sizeof ctx->reanchor);
    ctx->frames = 0u;
    ctx->last_number = 0u;
    ctx->last_time_s = 0.0;
    ctx->state = HDA_STATE_EMPTY;
}

int hda_init(hda_ctx_t *ctx, const hda_config_t *cfg)
{
    hda_grid_t g;
    int st;
    if (ctx == NULL || cfg == NULL) {
        return HDA_ERR_NULL;
    }
    st = hda_sensor_check(&cfg->sensor);
    if (st != HDA_OK) {
        return st;
    }
    st = hda_grid_init(&g, cfg->grid.x0, cfg->grid.y0, cfg->grid.cell, cfg->grid.rows, cfg->grid.cols);
    if (st != HDA_OK) {
        return st;
    }
    st = hda_sr_check_cfg(&cfg->sr);
    if (st != HDA_OK) {
        return st;
    }
    st = hda_reg_check_cfg(&cfg->reg);
    if (st != HDA_OK) {
        return st;
    }
    ctx->magic = 0u;
    ctx->cfg = *cfg;
    ctx->cfg.grid = g;
    st = hda_sensor_init(&ctx->sensor, &cfg->sensor);
    if (st != HDA_OK) {
        return st;
    }
    hda_sr_prepare(&ctx->sr, &ctx->cfg.sensor, &ctx->cfg.sr);
    clear_map(ctx);
    ctx->magic = HDA_CTX_MAGIC;
    return HDA_OK;
}

int hda_reset(hda_ctx_t *ctx)
{
    if (ctx == NULL) {
        return HDA_ERR_NULL;
    }
    if (!ctx_ok(ctx)) {
        return HDA_ERR_NOT_INIT;
    }
    clear_map(ctx);
    return HDA_OK;
}

static int check_pose(const hda_pose_t *p)
{
    if (!hda_v3_is_finite(p->t) || !hda_q_is_unit(p->q, 1.0e-6)) {
        return HDA_ERR_POSE;
    }
    if (fabs(p->t.x) > 1.0e6 || fabs(p->t.y) > 1.0e6 || fabs(p->t.z) > 1.0e6) {
        return HDA_ERR_POSE;
    }
    return HDA_OK;
}

/* The checks of a frame against the context, before any state changes: HDA_OK or the error. */
static int frame_checks(const hda_ctx_t *ctx, const hda_frame_t *frame)
{
    if (!ctx_ok(ctx)) {
        return HDA_ERR_NOT_INIT;
    }
    if (ctx->state != HDA_STATE_EMPTY && ctx->state != HDA_STATE_ACCUM) {
        return HDA_ERR_STATE;
    }
    if (frame->range == NULL) {
        return HDA_ERR_NULL;
    }
    if (frame->cols != ctx->cfg.sensor.cols || frame->rows != ctx->cfg.sensor.rows) {
        return HDA_ERR_FRAME_SIZE;
    }
    if (!isfinite(frame->time_s)) {
        return HDA_ERR_NOT_FINITE;
    }
    if (ctx->frames > 0u && (frame->number <= ctx->last_number || !(frame->time_s > ctx->last_time_s))) {
        return HDA_ERR_FRAME_ORDER;
    }
    return check_pose(&frame->prior);
}

/* Stages of a frame between hda_push_begin and hda_push_end (ctx->part_stage). */
enum { STAGE_GN = 0, STAGE_PIXELS = 1, STAGE_SPLAT = 2, STAGE_REFRESH = 3, STAGE_DONE = 4 };

/* The registration template follows the map, a bounded slice per frame: its rounds, or none. */
static void start_refresh(hda_ctx_t *ctx)
{
    hda_reg_env_t env = reg_env(ctx);
    ctx->part_stage = STAGE_DONE;
    if (hda_reg_refresh_begin(&ctx->reg, &env) && hda_reg_refresh_plan(&ctx->reg, reg_work(ctx), &env)) {
        ctx->part_stage = STAGE_REFRESH;
    }
}

/* Registration over: the frame's pose; the back-projection is set up when the frame is used. */
static void after_registration(hda_ctx_t *ctx, const hda_pose_t *pose)
{
    /* never smear a frame of unknown pose into the map: reported, not used. (A frame over too little
     * map to register against is HDA_REG_PRIOR_USED instead, and used, so that the map grows:
     * register.c, too_little_map.) */
    ctx->part_bp = (ctx->part_res.reg_status != HDA_REG_NOT_CONVERGED) ? 1u : 0u;
    if (ctx->part_bp != 0u) {
        hda_sr_bp_begin(&ctx->sr, &ctx->sensor, &ctx->cfg.grid, &ctx->cfg.sr, ctx->part_frame, pose);
        ctx->part_stage = STAGE_PIXELS;
    } else {
        start_refresh(ctx);
    }
}

/* The map's first frame is kept for the re-anchoring at the finish (reanchor below). */
static void keep_anchor(hda_ctx_t *ctx, const hda_frame_t *frame)
{
    hda_anchor_frame_t *a = &ctx->anchor;
    const size_t n = (size_t)frame->cols * frame->rows; /* = the configured FPA: frame_checks */
    memcpy(a->range, frame->range, n * sizeof a->range[0]);
    a->has_flags = (frame->flags != NULL) ? 1u : 0u;
    if (frame->flags != NULL) {
        memcpy(a->flags, frame->flags, n);
    }
    a->number = frame->number;
    a->time_s = frame->time_s;
    a->prior = frame->prior;
    a->kept = 1u;
}

int hda_push_begin(hda_ctx_t *ctx, const hda_frame_t *frame, uint32_t nparts, hda_frame_result_t *res)
{
    hda_pose_t pose;
    hda_reg_env_t env;
    int st;
    if (ctx == NULL || frame == NULL || res == NULL) {
        return HDA_ERR_NULL;
    }
    st = frame_checks(ctx, frame);
    if (st != HDA_OK) {
        return st;
    }
    if (nparts < 1u || nparts > (uint32_t)HDA_MAX_PARTS) {
        return HDA_ERR_PART;
    }
    if (ctx->frames == 0u) {
        keep_anchor(ctx, frame);
    }
    memset(&ctx->part_res, 0, sizeof ctx->part_res);
    ctx->part_res.number = frame->number;
    env = reg_env(ctx);
    st = hda_reg_begin(&ctx->reg, reg_work(ctx), &env, frame, &pose, &ctx->part_res);
    *res = ctx->part_res;
    if (st != HDA_OK) {
        return st;
    }
    ctx->part_n = nparts;
    ctx->part_frame = frame;
    if (ctx->reg.gn.active != 0u) {
        ctx->part_stage = STAGE_GN;
    } else {
        after_registration(ctx, &pose);
    }
    ctx->state = HDA_STATE_FRAME;
    return HDA_OK;
}

/* HDA_OK when ctx is initialised and in state (between a begin and its end), else the error. */
static int rounds_open(const hda_ctx_t *ctx, uint32_t state)
{
    if (ctx == NULL) {
        return HDA_ERR_NULL;
    }
    if (!ctx_ok(ctx)) {
        return HDA_ERR_NOT_INIT;
    }
    return (ctx->state == state) ? HDA_OK : HDA_ERR_STATE;
}

/* HDA_OK when ctx holds a frame between hda_push_begin and hda_push_end, else the error. */
static int frame_open(const hda_ctx_t *ctx)
{
    return rounds_open(ctx, HDA_STATE_FRAME);
}

int hda_push_work(hda_ctx_t *ctx, uint32_t part, uint32_t nparts)
{
    hda_reg_env_t env;
    const int st = frame_open(ctx);
    if (st != HDA_OK) {
        return st;
    }
    if (nparts != ctx->part_n || part >= nparts) {
        return HDA_ERR_PART;
    }
    switch (ctx->part_stage) {
    case STAGE_GN:
        env = reg_env(ctx);
        hda_reg_gn_work(&ctx->reg, &ctx->reg.gn, reg_work(ctx), &env, ctx->part_frame, part, nparts);
        break;
    case STAGE_PIXELS:
        hda_sr_bp_pixels(&ctx->sr, &ctx->sensor, &ctx->cfg.grid, &ctx->cfg.sr, ctx->part_frame, part, nparts);
        break;
    case STAGE_SPLAT:
        hda_sr_bp_splat(&ctx->sr, &ctx->sensor, &ctx->cfg.grid, &ctx->cfg.sr, ctx->part_frame, part, nparts);
        break;
    case STAGE_REFRESH:
        env = reg_env(ctx);
        hda_reg_refresh_work(&ctx->reg, reg_work(ctx), &env, part, nparts, &ctx->reg.rf_live[part]);
        break;
    default:
        break; /* STAGE_DONE: nothing left to split */
    }
    return HDA_OK;
}

int hda_push_step(hda_ctx_t *ctx)
{
    hda_reg_env_t env;
    hda_pose_t pose;
    const int st = frame_open(ctx);
    if (st != HDA_OK) {
        return st;
    }
    switch (ctx->part_stage) {
    case STAGE_GN:
        env = reg_env(ctx);
        if (hda_reg_gn_step(&ctx->reg.gn, &env)) {
            return HDA_PUSH_MORE; /* another Gauss-Newton step */
        }
        (void)hda_reg_end(&ctx->reg, &env, ctx->part_frame, &pose, &ctx->part_res);
        after_registration(ctx, &pose);
        break;
    case STAGE_PIXELS:
        ctx->part_stage = STAGE_SPLAT;
        break;
    case STAGE_SPLAT:
        start_refresh(ctx);
        break;
    case STAGE_REFRESH:
        env = reg_env(ctx);
        hda_reg_refresh_commit(&ctx->reg, ctx->part_n);
        if (!hda_reg_refresh_plan(&ctx->reg, reg_work(ctx), &env)) {
            ctx->part_stage = STAGE_DONE;
        }
        break;
    default:
        break;
    }
    return (ctx->part_stage == STAGE_DONE) ? HDA_OK : HDA_PUSH_MORE;
}

int hda_push_end(hda_ctx_t *ctx, hda_frame_result_t *res)
{
    const hda_frame_t *frame;
    int st = (res == NULL) ? HDA_ERR_NULL : frame_open(ctx);
    if (st != HDA_OK) {
        return st;
    }
    if (ctx->part_stage != STAGE_DONE) {
        return HDA_ERR_STATE;
    }
    frame = ctx->part_frame;
    if (ctx->part_bp != 0u) {
        st = hda_sr_bp_end(&ctx->sr, &ctx->sensor, &ctx->cfg.grid, &ctx->cfg.sr, frame, ctx->part_n,
                           &ctx->part_res);
    }
    /* A frame that saw nothing of the DEM is reported but still orders time. */
    ctx->frames++;
    ctx->last_number = frame->number;
    ctx->last_time_s = frame->time_s;
    ctx->state = HDA_STATE_ACCUM;
    ctx->part_frame = NULL;
    *res = ctx->part_res;
    return st;
}

int hda_push_frame(hda_ctx_t *ctx, const hda_frame_t *frame, hda_frame_result_t *res)
{
    uint32_t guard;
    int st = hda_push_begin(ctx, frame, 1u, res);
    if (st != HDA_OK) {
        return st;
    }
    /* at most HDA_PUSH_MAX_STEPS steps: max_iter on each registration level, then two */
    for (guard = 0u; guard < (uint32_t)HDA_PUSH_MAX_STEPS; guard++) {
        st = hda_push_work(ctx, 0u, 1u);
        if (st == HDA_OK) {
            st = hda_push_step(ctx);
        }
        if (st != HDA_PUSH_MORE) {
            break;
        }
    }
    if (st != HDA_OK) {
        return st; /* not reached: the context is in HDA_STATE_FRAME with one part */
    }
    return hda_push_end(ctx, res);
}

/* Pixels of the anchor frame's mean range (anchor_ground_offset): every this-many-th. */
#define HDA_REANCHOR_RANGE_STEP 7u

/* Distance between the ground points that Q_0 and P_0 give the anchor frame's central pixel at its mean valid
 * range: the map's offset where frame 0 saw it (the translations alone differ by the tilt / shift ambiguity of a
 * narrow field of view). */
static double anchor_ground_offset(const hda_ctx_t *ctx, const hda_pose_t *q0)
{
    const hda_anchor_frame_t *a = &ctx->anchor;
    const hda_sensor_cfg_t *sc = &ctx->cfg.sensor;
    const uint32_t n = sc->cols * sc->rows;
    double sum = 0.0;
    uint32_t k, used = 0u;
    hda_vec3_t p;
    for (k = 0u; k < n; k += HDA_REANCHOR_RANGE_STEP) {
        const double r = (double)a->range[k];
        if (hda_sensor_range_ok(sc, r) && (a->has_flags == 0u || a->flags[k] == 0u)) {
            sum += r;
            used++;
        }
    }
    if (used == 0u) {
        return 0.0;
    }
    p = hda_v3_scale(hda_sensor_dir(sc, sc->cx, sc->cy), sum / (double)used);
    return hda_v3_norm(hda_v3_sub(hda_pose_apply(q0, p), hda_pose_apply(&a->prior, p)));
}

/*
 * Re-anchoring (docs/algorithms.md, Registration, "Re-anchoring"; issue 15 item 3): the kept first frame is
 * registered once more, against the finished map's template, which is still in the scratch arrays that
 * the finish overwrites next. The prediction is the anchor's prior with the navigation walk over the
 * map's life (the map frame cannot have left the anchor by more than the walk the registration followed).
 * One core, before the rounds. The registration's state between frames is put back afterwards, so that
 * a finish that ends in an error leaves the map open to frames as it was.
 */
static void reanchor(hda_ctx_t *ctx)
{
    hda_reanchor_t *ra = &ctx->reanchor;
    const hda_anchor_frame_t *a = &ctx->anchor;
    hda_reg_t *reg = &ctx->reg;
    memset(ra, 0, sizeof *ra);
    ra->status = HDA_REANCHOR_PRIOR;
    ra->reg_status = HDA_REG_PRIOR_USED;
    ra->anchor_prior = hda_pose_identity();
    ra->anchor_map = ra->anchor_prior;
    if (!a->kept) {
        return;
    }
    ra->number = a->number;
    ra->anchor_prior = a->prior;
    ra->anchor_map = a->prior;
    if (!ctx->cfg.reg.enable || ctx->frames <= ctx->cfg.reg.anchor_frames || !reg->ready) {
        return; /* nothing was registered: the map frame is the anchors' */
    }
    {
        hda_reg_env_t env = reg_env(ctx);
        const double fp = reg->footprint_m, lt = reg->last_time_s;
        const hda_vec3_t dw = reg->last_dw, dt = reg->last_dt;
        const uint32_t have = reg->have_last;
        double cov[36];
        hda_frame_t f;
        hda_frame_result_t res;
        hda_pose_t pose;
        int st;
        memcpy(cov, reg->last_cov, sizeof cov);
        /* the finest level only: the map frame is centimetres off the anchor, well inside the finest level's
         * reach (its template is the map box-averaged over a pixel footprint), and the coarser levels' steps are
         * what the finish's budget cannot spare (docs/algorithms.md) */
        env.finest_only = 1u;
        f.number = a->number;
        f.time_s = ctx->last_time_s;
        f.cols = ctx->cfg.sensor.cols;
        f.rows = ctx->cfg.sensor.rows;
        f.range = a->range;
        f.flags = (a->has_flags != 0u) ? a->flags : NULL;
        f.prior = a->prior;
        reg->last_dw = hda_v3(0.0, 0.0, 0.0);
        reg->last_dt = hda_v3(0.0, 0.0, 0.0);
        memset(reg->last_cov, 0, sizeof reg->last_cov);
        reg->last_time_s = a->time_s;
        reg->have_last = 1u;
        memset(&res, 0, sizeof res);
        st = hda_reg_register(reg, reg_work(ctx), &env, &f, &pose, &res);
        reg->footprint_m = fp;
        reg->last_time_s = lt;
        reg->last_dw = dw;
        reg->last_dt = dt;
        reg->have_last = have;
        memcpy(reg->last_cov, cov, sizeof cov);
        ra->reg_status = res.reg_status;
        ra->iterations = res.iterations;
        if (st == HDA_OK && (res.reg_status == HDA_REG_CONVERGED || res.reg_status == HDA_REG_DEGENERATE)) {
            ra->status = HDA_REANCHOR_DONE;
            ra->anchor_map = pose;
            ra->offset_m = anchor_ground_offset(ctx, &pose);
            ra->offset_rad = hda_q_angle_between(pose.q, a->prior.q);
            ra->residual_rms_m = res.residual_rms_m;
            ra->inlier_frac = res.inlier_frac;
            memcpy(ra->cov, res.cov, sizeof ra->cov);
        }
    }
}

int hda_finish_begin(hda_ctx_t *ctx, uint32_t nparts)
{
    if (ctx == NULL) {
        return HDA_ERR_NULL;
    }
    if (!ctx_ok(ctx)) {
        return HDA_ERR_NOT_INIT;
    }
    if (ctx->state != HDA_STATE_ACCUM) {
        return HDA_ERR_STATE;
    }
    if (nparts < 1u || nparts > (uint32_t)HDA_MAX_PARTS || !hda_sr_fin_fits(&ctx->cfg.grid, nparts)) {
        return HDA_ERR_PART;
    }
    reanchor(ctx);
    hda_sr_fin_begin(&ctx->sr, nparts);
    ctx->part_n = nparts;
    ctx->state = HDA_STATE_FINISHING;
    return HDA_OK;
}

/* HDA_OK when ctx is between hda_finish_begin and hda_finish_end, else the error. */
static int finish_open(const hda_ctx_t *ctx)
{
    return rounds_open(ctx, HDA_STATE_FINISHING);
}

int hda_finish_work(hda_ctx_t *ctx, uint32_t part, uint32_t nparts)
{
    const int st = finish_open(ctx);
    if (st != HDA_OK) {
        return st;
    }
    if (nparts != ctx->part_n || part >= nparts) {
        return HDA_ERR_PART;
    }
    hda_sr_fin_work(&ctx->sr, &ctx->cfg.sr, &ctx->cfg.grid, part, nparts);
    return HDA_OK;
}

int hda_finish_step(hda_ctx_t *ctx)
{
    const int st = finish_open(ctx);
    if (st != HDA_OK) {
        return st;
    }
    return (hda_sr_fin_step(&ctx->sr, &ctx->cfg.grid, &ctx->cfg.sr) != 0) ? HDA_PUSH_MORE : HDA_OK;
}

int hda_finish_end(hda_ctx_t *ctx)
{
    int st = finish_open(ctx);
    if (st != HDA_OK) {
        return st;
    }
    if (hda_sr_fin_step_more(&ctx->sr)) {
        return HDA_ERR_STATE; /* rounds are still to run */
    }
    st = (int)ctx->sr.fin.status;
    if (st == HDA_OK) {
        /* the map's parameter-free quality, for hda_run_haa's operating point (one core); a map without
         * it (no PSF, no hit) is finished all the same, and the operating point then reports
         * HDA_ERR_HAA_QUALITY */
        st = hda_sr_quality_measure(&ctx->sr, &ctx->cfg.grid, &ctx->cfg.sr, &ctx->mapm);
        st = (st == HDA_ERR_HAA_QUALITY) ? HDA_OK : st;
    }
    /* a map without data stays open to frames, as before the finish */
    ctx->state = (st == HDA_OK) ? HDA_STATE_FINISHED : HDA_STATE_ACCUM;
    return st;
}

int hda_finish_dem(hda_ctx_t *ctx)
{
    uint32_t guard;
    int st = hda_finish_begin(ctx, 1u);
    if (st != HDA_OK) {
        return st;
    }
    /* at most HDA_FINISH_MAX_STEPS rounds (8 per Van Cittert iteration) */
    for (guard = 0u; guard < (uint32_t)HDA_FINISH_MAX_STEPS; guard++) {
        st = hda_finish_work(ctx, 0u, 1u);
        if (st == HDA_OK) {
            st = hda_finish_step(ctx);
        }
        if (st != HDA_PUSH_MORE) {
            break;
        }
    }
    if (st != HDA_OK) {
        return (st == HDA_PUSH_MORE) ? HDA_ERR_PART : st; /* not reached: the finish ends within its rounds */
    }
    return hda_finish_end(ctx);
}

int hda_load_dem(hda_ctx_t *ctx, const float *dem, const uint16_t *hits, uint32_t rows, uint32_t cols)
{
    size_t n, k, n_data = 0u;
    if (ctx == NULL || dem == NULL) {
        return HDA_ERR_NULL;
    }
    if (!ctx_ok(ctx)) {
        return HDA_ERR_NOT_INIT;
    }
    if (rows != ctx->cfg.grid.rows || cols != ctx->cfg.grid.cols) {
        return HDA_ERR_DEM_SHAPE; /* the shape, not only the number of cells */
    }
    n = (size_t)rows * cols;
    for (k = 0u; k < n; k++) {
        if (isfinite(dem[k])) {
            if (fabsf(dem[k]) > 1.0e6f) {
                return HDA_ERR_RANGE;
            }
            n_data++;
        }
    }
    if (n_data == 0u) {
        return HDA_ERR_DEM_EMPTY;
    }
    clear_map(ctx);
    for (k = 0u; k < n; k++) {
        float z = isfinite(dem[k]) ? dem[k] : NAN;
        uint16_t h = (hits != NULL) ? hits[k] : (uint16_t)UINT16_MAX;
        if (!isfinite(z)) {
            h = 0u;
        }
        ctx->sr.dem[k] = z;
        ctx->sr.dem_raw[k] = z;
        ctx->sr.hits[k] = h;
    }
    ctx->state = HDA_STATE_FINISHED;
    return HDA_OK;
}

/* Requirement-derived operating point (h_tol_psf 2): from the finished map's quality measured by
 * hda_finish_dem, derive the tolerances and margin (docs/algorithms.md), write them into p (the given margin
 * is added). */
static int haa_oppoint(hda_ctx_t *ctx, hda_haa_params_t *p, hda_haa_oppoint_t *op)
{
    static hda_haa_mapq_t q; /* 4 KiB: kept off the stack; single-threaded library */
    double h_ref;
    int st = hda_haa_check_params(p, &ctx->cfg.grid);
    if (st != HDA_OK) {
        return st;
    }
    h_ref = hda_haa_ref_height(p->h_tol_m, HDA_HAA_REF_HD_RATIO, p->radius_m);
    if (!isfinite(h_ref)) {
        return HDA_ERR_HAA_TOL;
    }
    st = hda_sr_quality_derive(&ctx->sr, &ctx->cfg.grid, &ctx->mapm, h_ref / HDA_HAA_REF_HD_RATIO, p->c_req, &q);
    if (st != HDA_OK) {
        return st;
    }
    st = hda_haa_oppoint(&q, p->h_tol_m, HDA_HAA_REF_HD_RATIO, HDA_HAA_DETECT_PROB, p->radius_m,
                         ctx->cfg.grid.cell, p->slope_tol_rad, op);
    if (st != HDA_OK) {
        return st;
    }
    p->h_tol_m = op->h_tol_m;
    p->margin_m += op->margin_m;
    p->slope_tol_rad = op->slope_tol_rad;
    return HDA_OK;
}

int hda_run_haa(hda_ctx_t *ctx, const hda_haa_params_t *params, hda_haa_result_t *res)
{
    int st;
    if (ctx == NULL || params == NULL || res == NULL) {
        return HDA_ERR_NULL;
    }
    if (!ctx_ok(ctx)) {
        return HDA_ERR_NOT_INIT;
    }
    if (ctx->state != HDA_STATE_FINISHED && ctx->state != HDA_STATE_HAA_DONE) {
        return HDA_ERR_STATE;
    }
    {
        hda_haa_params_t p = *params;
        hda_haa_oppoint_t op;
        memset(&op, 0, sizeof op);
        if (p.h_tol_psf == 1u && isfinite(p.h_tol_m)) {
            /* PSF-compensated threshold: the DEM keeps rock_gain of a reference rock's height */
            p.h_tol_m *= ctx->sr.rock_gain;
        } else if (p.h_tol_psf == HDA_HAA_OP_REQUIREMENT) {
            /* operating point from the detection requirement and this map's measured quality */
            st = haa_oppoint(ctx, &p, &op);
            if (st != HDA_OK) {
                return st;
            }
        }
        st = hda_haa_run(&ctx->haa, &ctx->cfg.grid, ctx->sr.dem, ctx->sr.hits, &p, ctx->class_map,
                         ctx->safe_map, &ctx->haa_result);
        if (st == HDA_OK && p.h_tol_psf == HDA_HAA_OP_REQUIREMENT) {
            ctx->haa_result.p_detect = op.p_detect;
            ctx->haa_result.ref_peak_m = op.ref_peak_m;
            ctx->haa_result.sigma_dem_m = op.sigma_dem_m;
            ctx->haa_result.sigma_dem_p50_m = op.sigma_dem_p50_m;
            ctx->haa_result.sigma_slope_rad = op.sigma_slope_rad;
            ctx->haa_result.op_met = op.met;
        }
    }
    if (st != HDA_OK) {
        return st;
    }
    *res = ctx->haa_result;
    ctx->state = HDA_STATE_HAA_DONE;
    return HDA_OK;
}

const float *hda_dem(const hda_ctx_t *ctx) { return ctx_ok(ctx) ? ctx->sr.dem : NULL; }
const float *hda_dem_raw(const hda_ctx_t *ctx) { return ctx_ok(ctx) ? ctx->sr.dem_raw : NULL; }
const uint16_t *hda_confidence(const hda_ctx_t *ctx) { return ctx_ok(ctx) ? ctx->sr.hits : NULL; }
const uint8_t *hda_class_map(const hda_ctx_t *ctx) { return ctx_ok(ctx) ? ctx->class_map : NULL; }
const uint8_t *hda_safe_map(const hda_ctx_t *ctx) { return ctx_ok(ctx) ? ctx->safe_map : NULL; }
const hda_grid_t *hda_get_grid(const hda_ctx_t *ctx) { return ctx_ok(ctx) ? &ctx->cfg.grid : NULL; }
double hda_rock_gain(const hda_ctx_t *ctx) { return ctx_ok(ctx) ? ctx->sr.rock_gain : 0.0; }

int hda_reanchor_result(const hda_ctx_t *ctx, hda_reanchor_t *out)
{
    if (ctx == NULL || out == NULL) {
        return HDA_ERR_NULL;
    }
    if (!ctx_ok(ctx)) {
        return HDA_ERR_NOT_INIT;
    }
    if ((ctx->state != HDA_STATE_FINISHED && ctx->state != HDA_STATE_HAA_DONE) ||
        ctx->reanchor.status == HDA_REANCHOR_NONE) {
        return HDA_ERR_STATE;
    }
    *out = ctx->reanchor;
    return HDA_OK;
}

/* D = P_0 Q_0^-1, or HDA_ERR_STATE for a record that holds no map frame, HDA_ERR_POSE for one that is not
 * a pair of poses. */
static int reanchor_delta(const hda_reanchor_t *ra, hda_pose_t *d)
{
    hda_pose_t qi;
    if (ra->status != HDA_REANCHOR_PRIOR && ra->status != HDA_REANCHOR_DONE) {
        return HDA_ERR_STATE;
    }
    if (check_pose(&ra->anchor_prior) != HDA_OK || check_pose(&ra->anchor_map) != HDA_OK) {
        return HDA_ERR_POSE;
    }
    qi = hda_pose_inverse(&ra->anchor_map);
    *d = hda_pose_compose(&ra->anchor_prior, &qi);
    return HDA_OK;
}

int hda_reanchor_pose(const hda_reanchor_t *ra, const hda_pose_t *in, hda_pose_t *out)
{
    hda_pose_t d, p;
    int st;
    if (ra == NULL || in == NULL || out == NULL) {
        return HDA_ERR_NULL;
    }
    st = reanchor_delta(ra, &d);
    if (st != HDA_OK) {
        return st;
    }
    if (check_pose(in) != HDA_OK) {
        return HDA_ERR_POSE;
    }
    p = hda_pose_compose(&d, in);
    *out = p;
    return HDA_OK;
}

int hda_reanchor_point(const hda_reanchor_t *ra, hda_vec3_t in, hda_vec3_t *out)
{
    hda_pose_t d;
    int st;
    if (ra == NULL || out == NULL) {
        return HDA_ERR_NULL;
    }
    st = reanchor_delta(ra, &d);
    if (st != HDA_OK) {
        return st;
    }
    if (!hda_v3_is_finite(in)) {
        return HDA_ERR_NOT_FINITE;
    }
    *out = hda_pose_apply(&d, in);
    return HDA_OK;
}

const float *hda_psf(const hda_ctx_t *ctx, uint32_t *half_width)
{
    if (!ctx_ok(ctx) || half_width == NULL) {
        return NULL;
    }
    *half_width = ctx->sr.psf_half;
    return ctx->sr.psf;
}

size_t hda_ctx_size(void) { return sizeof(hda_ctx_t); }
size_t hda_config_size(void) { return sizeof(hda_config_t); }
size_t hda_frame_size(void) { return sizeof(hda_frame_t); }
size_t hda_frame_result_size(void) { return sizeof(hda_frame_result_t); }
size_t hda_reanchor_size(void) { return sizeof(hda_reanchor_t); }
size_t hda_psf_side(void) { return (size_t)HDA_PSF_MAX_SIDE; }
