"""hda status codes (fsw/include/hda/hda_status.h) and the link exception."""

STATUS = {
    0: "HDA_OK", -1: "HDA_ERR_NULL", -2: "HDA_ERR_NOT_INIT", -3: "HDA_ERR_STATE",
    -4: "HDA_ERR_NOT_FINITE", -5: "HDA_ERR_RANGE",
    -20: "HDA_ERR_FPA_SIZE", -21: "HDA_ERR_FOCAL", -22: "HDA_ERR_PRINCIPAL", -23: "HDA_ERR_GRID_SIZE",
    -24: "HDA_ERR_CELL_SIZE", -25: "HDA_ERR_GRID_ORIGIN", -26: "HDA_ERR_RANGE_LIMITS",
    -27: "HDA_ERR_SR_PARAM", -28: "HDA_ERR_REG_PARAM", -29: "HDA_ERR_BEAM",
    -40: "HDA_ERR_FRAME_SIZE", -41: "HDA_ERR_POSE", -42: "HDA_ERR_FRAME_ORDER", -43: "HDA_ERR_NO_DATA",
    -44: "HDA_ERR_SINGULAR",
    -45: "HDA_ERR_PART",
    -60: "HDA_ERR_HAA_RADIUS", -61: "HDA_ERR_HAA_TOL", -62: "HDA_ERR_HAA_STEP", -63: "HDA_ERR_HAA_CONF",
    -64: "HDA_ERR_HAA_STATE", -65: "HDA_ERR_HAA_WEIGHTS", -66: "HDA_ERR_HAA_SITES", -67: "HDA_ERR_HAA_DIVERT",
    -68: "HDA_ERR_DEM_EMPTY", -69: "HDA_ERR_HAA_QUALITY", -70: "HDA_ERR_DEM_SHAPE", -71: "HDA_ERR_HAA_CLEAR",
    -80: "HDA_ERR_CRC", -81: "HDA_ERR_LENGTH", -82: "HDA_ERR_APID", -83: "HDA_ERR_FRAMING",
    -84: "HDA_ERR_OVERFLOW", -85: "HDA_ERR_SEQUENCE", -86: "HDA_ERR_VERSION", -87: "HDA_ERR_MSG",
    -88: "HDA_ERR_TIMEOUT", -89: "HDA_ERR_IO", -90: "HDA_ERR_BUSY", -91: "HDA_ERR_ABORTED",
}
CODE = {v: k for k, v in STATUS.items()}

ERR_CRC = -80
ERR_LENGTH = -81
ERR_APID = -82
ERR_FRAMING = -83
ERR_OVERFLOW = -84
ERR_SEQUENCE = -85
ERR_VERSION = -86
ERR_MSG = -87
ERR_TIMEOUT = -88
ERR_IO = -89
ERR_BUSY = -90
ERR_ABORTED = -91


def status_name(code):
    return STATUS.get(int(code), "HDA_STATUS_%d" % int(code))


class LinkError(Exception):
    """A link or command failure carrying an hda status code."""

    def __init__(self, code, what=""):
        self.code = int(code)
        super().__init__("%s%s" % (status_name(code), (": " + what) if what else ""))
