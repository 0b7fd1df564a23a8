/* CRC-16/CCITT-FALSE and CRC-32C (Castagnoli), table-free bitwise-by-nibble.
 * Pure functions: no OS, no allocation. Incremental use: pass the previous
 * return value as crc (start with the *_INIT value, finish with *_final). */
#ifndef HDA_LINK_CRC_H
#define HDA_LINK_CRC_H

#include <stddef.h>
#include <stdint.h>

/** CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, no reflection, no xorout. Check "123456789" = 0x29B1. */
#define HDA_CRC16_INIT 0xFFFFu
uint16_t hda_crc16_update(uint16_t crc, const uint8_t *data, size_t n);
uint16_t hda_crc16(const uint8_t *data, size_t n);

/** CRC-32C: poly 0x1EDC6F41 (reflected 0x82F63B78), init/xorout 0xFFFFFFFF, reflected. Check = 0xE3069283. */
#define HDA_CRC32C_INIT 0xFFFFFFFFu
uint32_t hda_crc32c_update(uint32_t crc, const uint8_t *data, size_t n);
uint32_t hda_crc32c_final(uint32_t crc);
uint32_t hda_crc32c(const uint8_t *data, size_t n);

#endif
