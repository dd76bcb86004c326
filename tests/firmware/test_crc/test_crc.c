/* CRC-32 and CRC-16 against their published check values. */
#include <unity.h>
#include "crc.h"
#include "fake_hal.h"

void setUp(void) { fake_reset(); }
void tearDown(void) {}

static const uint8_t check[] = "123456789";

static void test_crc32_check_value(void)
{
    /* CRC-32/ISO-HDLC (zlib's crc32) of "123456789" */
    TEST_ASSERT_EQUAL_HEX32(0xCBF43926u, crc32_buf(check, 9));
    TEST_ASSERT_EQUAL_HEX32(0x00000000u, crc32_buf(check, 0));
}

static void test_crc32_running_form_matches(void)
{
    uint32_t c = CRC32_INIT;
    int i;
    for (i = 0; i < 9; i++)
        c = crc32_update(c, check[i]);
    TEST_ASSERT_EQUAL_HEX32(0xCBF43926u, ~c);
}

static void test_crc16_check_value(void)
{
    /* CRC-16/CCITT-FALSE of "123456789" (= binascii.crc_hqx(b"123456789", 0xFFFF)) */
    TEST_ASSERT_EQUAL_HEX16(0x29B1u, crc16_buf(check, 9));
}

static void test_crc_detects_every_single_bit_flip(void)
{
    uint8_t b[40];
    int i, bit;
    uint32_t c32;
    uint16_t c16;
    for (i = 0; i < 40; i++)
        b[i] = (uint8_t)(i * 37 + 5);
    c32 = crc32_buf(b, 40);
    c16 = crc16_buf(b, 40);
    for (i = 0; i < 40; i++)
        for (bit = 0; bit < 8; bit++) {
            b[i] ^= (uint8_t)(1u << bit);
            TEST_ASSERT_TRUE(crc32_buf(b, 40) != c32);
            TEST_ASSERT_TRUE(crc16_buf(b, 40) != c16);
            b[i] ^= (uint8_t)(1u << bit);
        }
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_crc32_check_value);
    RUN_TEST(test_crc32_running_form_matches);
    RUN_TEST(test_crc16_check_value);
    RUN_TEST(test_crc_detects_every_single_bit_flip);
    return UNITY_END();
}
