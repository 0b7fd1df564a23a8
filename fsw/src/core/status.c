/* Names of the status codes. */
#include "hda/hda_status.h"

const char *hda_status_str(int status)
{
    switch (status) {
    case HDA_OK: return "HDA_OK";
    case HDA_ERR_NULL: return "HDA_ERR_NULL";
    case HDA_ERR_NOT_INIT: return "HDA_ERR_NOT_INIT";
    case HDA_ERR_STATE: return "HDA_ERR_STATE";
    case HDA_ERR_NOT_FINITE: return "HDA_ERR_NOT_FINITE";
    case HDA_ERR_RANGE: return "HDA_ERR_RANGE";
    case HDA_ERR_FPA_SIZE: return "HDA_ERR_FPA_SIZE";
    case HDA_ERR_FOCAL: return "HDA_ERR_FOCAL";
    case HDA_ERR_PRINCIPAL: return "HDA_ERR_PRINCIPAL";
    case HDA_ERR_GRID_SIZE: return "HDA_ERR_GRID_SIZE";
    case HDA_ERR_CELL_SIZE: return "HDA_ERR_CELL_SIZE";
    case HDA_ERR_GRID_ORIGIN: return "HDA_ERR_GRID_ORIGIN";
    case HDA_ERR_RANGE_LIMITS: return "HDA_ERR_RANGE_LIMITS";
    case HDA_ERR_SR_PARAM: return "HDA_ERR_SR_PARAM";
    case HDA_ERR_REG_PARAM: return "HDA_ERR_REG_PARAM";
    case HDA_ERR_BEAM: return "HDA_ERR_BEAM";
    case HDA_ERR_FRAME_SIZE: return "HDA_ERR_FRAME_SIZE";
    case HDA_ERR_POSE: return "HDA_ERR_POSE";
    case HDA_ERR_FRAME_ORDER: return "HDA_ERR_FRAME_ORDER";
    case HDA_ERR_NO_DATA: return "HDA_ERR_NO_DATA";
    case HDA_ERR_SINGULAR: return "HDA_ERR_SINGULAR";
    case HDA_ERR_PART: return "HDA_ERR_PART";
    case HDA_ERR_HAA_RADIUS: return "HDA_ERR_HAA_RADIUS";
    case HDA_ERR_HAA_TOL: return "HDA_ERR_HAA_TOL";
    case HDA_ERR_HAA_STEP: return "HDA_ERR_HAA_STEP";
    case HDA_ERR_HAA_CONF: return "HDA_ERR_HAA_CONF";
    case HDA_ERR_HAA_STATE: return "HDA_ERR_HAA_STATE";
    case HDA_ERR_HAA_WEIGHTS: return "HDA_ERR_HAA_WEIGHTS";
    case HDA_ERR_HAA_SITES: return "HDA_ERR_HAA_SITES";
    case HDA_ERR_HAA_DIVERT: return "HDA_ERR_HAA_DIVERT";
    case HDA_ERR_HAA_QUALITY: return "HDA_ERR_HAA_QUALITY";
    case HDA_ERR_HAA_CLEAR: return "HDA_ERR_HAA_CLEAR";
    case HDA_ERR_DEM_EMPTY: return "HDA_ERR_DEM_EMPTY";
    case HDA_ERR_DEM_SHAPE: return "HDA_ERR_DEM_SHAPE";
    case HDA_ERR_CRC: return "HDA_ERR_CRC";
    case HDA_ERR_LENGTH: return "HDA_ERR_LENGTH";
    case HDA_ERR_APID: return "HDA_ERR_APID";
    case HDA_ERR_FRAMING: return "HDA_ERR_FRAMING";
    case HDA_ERR_OVERFLOW: return "HDA_ERR_OVERFLOW";
    case HDA_ERR_SEQUENCE: return "HDA_ERR_SEQUENCE";
    case HDA_ERR_VERSION: return "HDA_ERR_VERSION";
    case HDA_ERR_MSG: return "HDA_ERR_MSG";
    case HDA_ERR_TIMEOUT: return "HDA_ERR_TIMEOUT";
    case HDA_ERR_IO: return "HDA_ERR_IO";
    case HDA_ERR_BUSY: return "HDA_ERR_BUSY";
    case HDA_ERR_ABORTED: return "HDA_ERR_ABORTED";
    default: return "HDA_ERR_UNKNOWN";
    }
}
