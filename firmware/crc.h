/* CRCs: CRC-32 (IEEE 802.3, reflected, as zlib's crc32) for plans and the
 * settings record; CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, as
 * Python's binascii.crc_hqx(data, 0xFFFF)) for upload frames. */
#ifndef FW_CRC_H
#define FW_CRC_H

#include <stdint.h>
#include "fw_config.h"

#define CRC32_INIT 0xFFFFFFFFUL
/* Running form: crc = crc32_update(CRC32_INIT, ...) ...; result = ~crc. */
uint32_t crc32_update(uint32_t crc, uint8_t byte);
uint32_t crc32_buf(const uint8_t *data, uint16_t len);

#define CRC16_INIT 0xFFFFu
uint16_t crc16_update(uint16_t crc, uint8_t byte);
uint16_t crc16_buf(const uint8_t *data, uint16_t len);

#endif
