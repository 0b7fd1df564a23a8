/**
 * @file hda_status.h
 * @brief Status codes returned by every function of the hda flight library.
 *
 * 0 is success, positive values are informational (never errors), negative
 * values are errors, one per class of fault so that telemetry can say why.
 */
#ifndef HDA_STATUS_H
#define HDA_STATUS_H

#ifdef __cplusplus
extern "C" {
#endif

typedef enum hda_status {
    HDA_OK = 0,

    /* Argument errors (-1 .. -19). */
    HDA_ERR_NULL = -1,            /**< a required pointer is NULL */
    HDA_ERR_NOT_INIT = -2,        /**< context not initialised by hda_init */
    HDA_ERR_STATE = -3,           /**< call not allowed in the current state */
    HDA_ERR_NOT_FINITE = -4,      /**< a number is NaN or infinite */
    HDA_ERR_RANGE = -5,           /**< a number is outside its allowed range */

    /* Configuration errors (-20 .. -39). */
    HDA_ERR_FPA_SIZE = -20,       /**< FPA rows/cols zero or above HDA_FPA_MAX_* */
    HDA_ERR_FOCAL = -21,          /**< focal length not positive or not finite */
    HDA_ERR_PRINCIPAL = -22,      /**< principal point outside the FPA */
    HDA_ERR_GRID_SIZE = -23,      /**< DEM rows/cols zero or above HDA_DEM_MAX_* */
    HDA_ERR_CELL_SIZE = -24,      /**< DEM cell size not positive or not finite */
    HDA_ERR_GRID_ORIGIN = -25,    /**< DEM origin not finite */
    HDA_ERR_RANGE_LIMITS = -26,   /**< range_min/range_max invalid */
    HDA_ERR_SR_PARAM = -27,       /**< a super-resolution parameter is invalid */
    HDA_ERR_REG_PARAM = -28,      /**< a registration parameter is invalid */
    HDA_ERR_BEAM = -29,           /**< beam profile parameter invalid */

    /* Frame errors (-40 .. -59). */
    HDA_ERR_FRAME_SIZE = -40,     /**< frame size differs from the configured FPA */
    HDA_ERR_POSE = -41,           /**< prior pose not finite or quaternion not unit */
    HDA_ERR_FRAME_ORDER = -42,    /**< frame time or number not increasing */
    HDA_ERR_NO_DATA = -43,        /**< frame has no usable pixel on the DEM */
    HDA_ERR_SINGULAR = -44,       /**< linear system singular or ill-conditioned */
    HDA_ERR_PART = -45,           /**< split of a frame or of the DEM finish invalid: parts outside
                                       [1, HDA_MAX_PARTS], part or stage out of range, or per-part buffers
                                       that do not fit (hda_push_begin / work, hda_finish_begin / work) */

    /* Map / HAA errors (-60 .. -79). */
    HDA_ERR_HAA_RADIUS = -60,     /**< footprint radius invalid or larger than the DEM */
    HDA_ERR_HAA_TOL = -61,        /**< elevation or slope tolerance invalid */
    HDA_ERR_HAA_STEP = -62,       /**< centre step invalid */
    HDA_ERR_HAA_CONF = -63,       /**< required confidence invalid */
    HDA_ERR_HAA_STATE = -64,      /**< vehicle state invalid */
    HDA_ERR_HAA_WEIGHTS = -65,    /**< score weights invalid */
    HDA_ERR_HAA_SITES = -66,      /**< number of sites invalid */
    HDA_ERR_HAA_DIVERT = -67,     /**< divert limit invalid */
    HDA_ERR_DEM_EMPTY = -68,      /**< no DEM cell has data */
    HDA_ERR_HAA_QUALITY = -69,    /**< the map carries no usable measured quality (PSF, hit spread) for the
                                       requirement-derived operating point */
    HDA_ERR_DEM_SHAPE = -70,      /**< a loaded DEM's rows or cols differ from the configured grid's */
    HDA_ERR_HAA_CLEAR = -71,      /**< site clearance invalid (not finite, < 0 or beyond HDA_HAA_MAX_RADIUS_CELLS cells) */

    /* Link / message errors (-80 .. -99). */
    HDA_ERR_CRC = -80,            /**< CRC mismatch */
    HDA_ERR_LENGTH = -81,         /**< length field inconsistent or oversize */
    HDA_ERR_APID = -82,           /**< unknown application process identifier */
    HDA_ERR_FRAMING = -83,        /**< byte-stream framing error (COBS, SLCAN, ISO-TP) */
    HDA_ERR_OVERFLOW = -84,       /**< output or reassembly buffer too small */
    HDA_ERR_SEQUENCE = -85,       /**< sequence counter or ISO-TP SN out of order */
    HDA_ERR_VERSION = -86,        /**< unsupported packet version or header flag */
    HDA_ERR_MSG = -87,            /**< message body malformed */
    HDA_ERR_TIMEOUT = -88,        /**< partial message abandoned after a timeout */
    HDA_ERR_IO = -89,             /**< port-layer I/O error */
    HDA_ERR_BUSY = -90,           /**< refused: a map downlink is running (ICD 4.5) */
    HDA_ERR_ABORTED = -91         /**< ended before completion by a later command or transfer */
} hda_status_t;

/** @brief Name of a status code ("HDA_OK", "HDA_ERR_NULL", ...); never NULL. */
const char *hda_status_str(int status);

#ifdef __cplusplus
}
#endif

#endif /* HDA_STATUS_H */
