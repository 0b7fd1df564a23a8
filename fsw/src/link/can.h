/* A CAN / CAN FD frame as the link layer sees it, and the FD length codes. */
#ifndef HDA_LINK_CAN_H
#define HDA_LINK_CAN_H

#include <stdint.h>

#define HDA_CAN_MAX_DATA 64u
#define HDA_CAN_SFF_MASK 0x7FFu
#define HDA_CAN_EFF_MASK 0x1FFFFFFFu

typedef struct hda_can_frame {
    uint32_t id;      /**< 11-bit or 29-bit identifier */
    uint8_t len;      /**< data bytes: 0..8 classic, 0..8,12,16,20,24,32,48,64 FD */
    uint8_t ext;      /**< 1 = 29-bit identifier */
    uint8_t fd;       /**< 1 = CAN FD frame */
    uint8_t brs;      /**< 1 = FD bit-rate switch */
    uint8_t rtr;      /**< 1 = remote request (classic only) */
    uint8_t data[HDA_CAN_MAX_DATA];
} hda_can_frame_t;

/** Length of DLC code 0..15 (FD table; classic codes 9..15 mean 8). */
uint8_t hda_can_dlc_to_len(uint8_t dlc, int fd);
/** Smallest DLC whose length is >= len (len <= 64). */
uint8_t hda_can_len_to_dlc(uint8_t len);
/** Smallest valid FD length >= len (len <= 64). */
uint8_t hda_can_fd_round(uint8_t len);

#endif
