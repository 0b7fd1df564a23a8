/* CAN FD length codes. */
#include "link/can.h"

static const uint8_t fd_len[16] = { 0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64 };

uint8_t hda_can_dlc_to_len(uint8_t dlc, int fd)
{
    if (dlc > 15u) {
        return 0;
    }
    if (!fd && dlc > 8u) {
        return 8;
    }
    return fd_len[dlc];
}

uint8_t hda_can_len_to_dlc(uint8_t len)
{
    uint8_t k;
    for (k = 0; k < 16u; k++) {
        if (fd_len[k] >= len) {
            return k;
        }
    }
    return 15;
}

uint8_t hda_can_fd_round(uint8_t len) { return fd_len[hda_can_len_to_dlc(len)]; }
