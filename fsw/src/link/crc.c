/* CRC-16/CCITT-FALSE and CRC-32C with 16-entry (nibble) tables in ROM. */
#include "link/crc.h"

static const uint16_t crc16_nib[16] = {
    0x0000u, 0x1021u, 0x2042u, 0x3063u, 0x4084u, 0x50A5u, 0x60C6u, 0x70E7u,
    0x8108u, 0x9129u, 0xA14Au, 0xB16Bu, 0xC18Cu, 0xD1ADu, 0xE1CEu, 0xF1EFu
};

/* Reflected CRC-32C nibble table: entry k = k processed through 4 steps of poly 0x82F63B78. */
static const uint32_t crc32c_nib[16] = {
    0x00000000u, 0x105EC76Fu, 0x20BD8EDEu, 0x30E349B1u,
    0x417B1DBCu, 0x5125DAD3u, 0x61C69362u, 0x7198540Du,
    0x82F63B78u, 0x92A8FC17u, 0xA24BB5A6u, 0xB21572C9u,
    0xC38D26C4u, 0xD3D3E1ABu, 0xE330A81Au, 0xF36E6F75u
};

uint16_t hda_crc16_update(uint16_t crc, const uint8_t *data, size_t n)
{
    size_t i;
    uint32_t c = crc;
    if (data == NULL) {
        return crc;
    }
    for (i = 0; i < n; i++) {
        c ^= (uint32_t)data[i] << 8;
        c = ((c << 4) & 0xFFFFu) ^ crc16_nib[(c >> 12) & 0xFu];
        c = ((c << 4) & 0xFFFFu) ^ crc16_nib[(c >> 12) & 0xFu];
    }
    return (uint16_t)c;
}

uint16_t hda_crc16(const uint8_t *data, size_t n)
{
    return hda_crc16_update((uint16_t)HDA_CRC16_INIT, data, n);
}

uint32_t hda_crc32c_update(uint32_t crc, const uint8_t *data, size_t n)
{
    size_t i;
    if (data == NULL) {
        return crc;
    }
    for (i = 0; i < n; i++) {
        crc ^= data[i];
        crc = (crc >> 4) ^ crc32c_nib[crc & 0xFu];
        crc = (crc >> 4) ^ crc32c_nib[crc & 0xFu];
    }
    return crc;
}

uint32_t hda_crc32c_final(uint32_t crc) { return crc ^ 0xFFFFFFFFu; }

uint32_t hda_crc32c(const uint8_t *data, size_t n)
{
    return hda_crc32c_final(hda_crc32c_update(HDA_CRC32C_INIT, data, n));
}
