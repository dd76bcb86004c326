#include "crc.h"
#include "fw_port.h"

/* Four-bit table: 64 bytes of ROM instead of the usual 1 KB. */
static const uint32_t crc32_nibble[16] FW_ROM = {
    0x00000000UL, 0x1DB71064UL, 0x3B6E20C8UL, 0x26D930ACUL, 0x76DC4190UL, 0x6B6B51F4UL,
    0x4DB26158UL, 0x5005713CUL, 0xEDB88320UL, 0xF00F9344UL, 0xD6D6A3E8UL, 0xCB61B38CUL,
    0x9B64C2B0UL, 0x86D3D2D4UL, 0xA00AE278UL, 0xBDBDF21CUL};

uint32_t crc32_update(uint32_t crc, uint8_t byte)
{
    crc ^= byte;
    crc = fw_rom_u32(&crc32_nibble[crc & 0x0Fu]) ^ (crc >> 4);
    crc = fw_rom_u32(&crc32_nibble[crc & 0x0Fu]) ^ (crc >> 4);
    return crc;
}

FW_NOINLINE uint32_t crc32_buf(const uint8_t *data, uint16_t len)
{
    uint32_t crc = CRC32_INIT;
    uint16_t i;
    for (i = 0; i < len; i++)
        crc = crc32_update(crc, data[i]);
    return ~crc;
}

uint16_t crc16_update(uint16_t crc, uint8_t byte)
{
    uint8_t i;
    crc ^= (uint16_t)((uint16_t)byte << 8);
    for (i = 0; i < 8u; i++)
        if (crc & 0x8000u)
            crc = (uint16_t)((uint16_t)(crc << 1) ^ 0x1021u);
        else
            crc = (uint16_t)(crc << 1);
    return crc;
}

uint16_t crc16_buf(const uint8_t *data, uint16_t len)
{
    uint16_t crc = CRC16_INIT;
    uint16_t i;
    for (i = 0; i < len; i++)
        crc = crc16_update(crc, data[i]);
    return crc;
}
