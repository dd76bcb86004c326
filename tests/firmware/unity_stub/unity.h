/* A STAND-IN for ThrowTheSwitch's Unity (https://www.throwtheswitch.org/unity),
 * used only when no real Unity is found (UNITY_ROOT, or a system install):
 * the tests are written against Unity's API so that `pio test -e native`
 * runs them with the real thing. This covers only the assertions the tests
 * use. It is honest: a failed assertion fails the test (the test stops, as
 * in Unity), the program exits nonzero, and the closing lines are Unity's
 * "N Tests M Failures K Ignored" followed by OK or FAIL. */
#ifndef UNITY_STUB_H
#define UNITY_STUB_H

#include <stdint.h>
#include <string.h>

#define UNITY_STUB 1

void setUp(void);
void tearDown(void);

void UnityBegin(const char *file);
int UnityEnd(void);
void UnityDefaultTestRun(void (*fn)(void), const char *name, int line);
void UnityFail(const char *msg, int line);
void UnityIgnore(const char *msg, int line);
void UnityMessage(const char *msg, int line);
void UnityAssertEqualNumber(int64_t expected, int64_t actual, const char *msg, int line, int hex);
void UnityAssertWithin(uint64_t delta, int64_t expected, int64_t actual, const char *msg, int line);
void UnityAssertEqualString(const char *expected, const char *actual, const char *msg, int line);
void UnityAssertEqualMemory(const void *expected, const void *actual, uint32_t len, const char *msg, int line);
void UnityAssertCompare(int64_t threshold, int64_t actual, int op, const char *msg, int line);

#define UNITY_BEGIN() UnityBegin(__FILE__)
#define UNITY_END() UnityEnd()
#define RUN_TEST(fn) UnityDefaultTestRun(fn, #fn, __LINE__)

#define TEST_FAIL_MESSAGE(msg) UnityFail((msg), __LINE__)
#define TEST_FAIL() UnityFail(NULL, __LINE__)
#define TEST_IGNORE_MESSAGE(msg) UnityIgnore((msg), __LINE__)
#define TEST_IGNORE() UnityIgnore(NULL, __LINE__)
#define TEST_MESSAGE(msg) UnityMessage((msg), __LINE__)
#define TEST_PASS() return

static inline const char *UnityMsgOr(const char *msg, const char *dflt) { return msg ? msg : dflt; }
#define TEST_ASSERT_MESSAGE(c, msg) do { if (!(c)) UnityFail(UnityMsgOr((msg), "Expression Evaluated To FALSE"), __LINE__); } while (0)
#define TEST_ASSERT(c) TEST_ASSERT_MESSAGE((c), "Expression Evaluated To FALSE")
#define TEST_ASSERT_TRUE(c) TEST_ASSERT_MESSAGE((c), "Expected TRUE Was FALSE")
#define TEST_ASSERT_FALSE(c) TEST_ASSERT_MESSAGE(!(c), "Expected FALSE Was TRUE")
#define TEST_ASSERT_TRUE_MESSAGE(c, msg) TEST_ASSERT_MESSAGE((c), (msg))
#define TEST_ASSERT_FALSE_MESSAGE(c, msg) TEST_ASSERT_MESSAGE(!(c), (msg))
#define TEST_ASSERT_NULL(p) TEST_ASSERT_MESSAGE((p) == NULL, "Expected NULL")
#define TEST_ASSERT_NOT_NULL(p) TEST_ASSERT_MESSAGE((p) != NULL, "Expected Non-NULL")
#define TEST_ASSERT_NULL_MESSAGE(p, msg) TEST_ASSERT_MESSAGE((p) == NULL, (msg))
#define TEST_ASSERT_NOT_NULL_MESSAGE(p, msg) TEST_ASSERT_MESSAGE((p) != NULL, (msg))

#define TEST_ASSERT_EQUAL_INT_MESSAGE(e, a, msg) UnityAssertEqualNumber((int64_t)(e), (int64_t)(a), (msg), __LINE__, 0)
#define TEST_ASSERT_EQUAL_HEX_MESSAGE(e, a, msg) UnityAssertEqualNumber((int64_t)(e), (int64_t)(a), (msg), __LINE__, 1)
#define TEST_ASSERT_EQUAL(e, a) TEST_ASSERT_EQUAL_INT_MESSAGE(e, a, NULL)
#define TEST_ASSERT_EQUAL_MESSAGE(e, a, m) TEST_ASSERT_EQUAL_INT_MESSAGE(e, a, m)
#define TEST_ASSERT_EQUAL_INT(e, a) TEST_ASSERT_EQUAL_INT_MESSAGE(e, a, NULL)
#define TEST_ASSERT_EQUAL_INT8(e, a) TEST_ASSERT_EQUAL_INT_MESSAGE(e, a, NULL)
#define TEST_ASSERT_EQUAL_INT16(e, a) TEST_ASSERT_EQUAL_INT_MESSAGE(e, a, NULL)
#define TEST_ASSERT_EQUAL_INT32(e, a) TEST_ASSERT_EQUAL_INT_MESSAGE(e, a, NULL)
#define TEST_ASSERT_EQUAL_UINT(e, a) TEST_ASSERT_EQUAL_INT_MESSAGE(e, a, NULL)
#define TEST_ASSERT_EQUAL_UINT8(e, a) TEST_ASSERT_EQUAL_INT_MESSAGE(e, a, NULL)
#define TEST_ASSERT_EQUAL_UINT16(e, a) TEST_ASSERT_EQUAL_INT_MESSAGE(e, a, NULL)
#define TEST_ASSERT_EQUAL_UINT32(e, a) TEST_ASSERT_EQUAL_INT_MESSAGE(e, a, NULL)
#define TEST_ASSERT_EQUAL_UINT8_MESSAGE(e, a, m) TEST_ASSERT_EQUAL_INT_MESSAGE(e, a, m)
#define TEST_ASSERT_EQUAL_UINT16_MESSAGE(e, a, m) TEST_ASSERT_EQUAL_INT_MESSAGE(e, a, m)
#define TEST_ASSERT_EQUAL_UINT32_MESSAGE(e, a, m) TEST_ASSERT_EQUAL_INT_MESSAGE(e, a, m)
#define TEST_ASSERT_EQUAL_INT32_MESSAGE(e, a, m) TEST_ASSERT_EQUAL_INT_MESSAGE(e, a, m)
#define TEST_ASSERT_EQUAL_HEX8(e, a) TEST_ASSERT_EQUAL_HEX_MESSAGE(e, a, NULL)
#define TEST_ASSERT_EQUAL_HEX16(e, a) TEST_ASSERT_EQUAL_HEX_MESSAGE(e, a, NULL)
#define TEST_ASSERT_EQUAL_HEX32(e, a) TEST_ASSERT_EQUAL_HEX_MESSAGE(e, a, NULL)
#define TEST_ASSERT_EQUAL_HEX32_MESSAGE(e, a, m) TEST_ASSERT_EQUAL_HEX_MESSAGE(e, a, m)

#define TEST_ASSERT_INT_WITHIN_MESSAGE(d, e, a, m) UnityAssertWithin((uint64_t)(d), (int64_t)(e), (int64_t)(a), (m), __LINE__)
#define TEST_ASSERT_INT_WITHIN(d, e, a) TEST_ASSERT_INT_WITHIN_MESSAGE(d, e, a, NULL)
#define TEST_ASSERT_INT32_WITHIN(d, e, a) TEST_ASSERT_INT_WITHIN_MESSAGE(d, e, a, NULL)
#define TEST_ASSERT_UINT32_WITHIN(d, e, a) TEST_ASSERT_INT_WITHIN_MESSAGE(d, e, a, NULL)
#define TEST_ASSERT_INT32_WITHIN_MESSAGE(d, e, a, m) TEST_ASSERT_INT_WITHIN_MESSAGE(d, e, a, m)

#define TEST_ASSERT_EQUAL_STRING(e, a) UnityAssertEqualString((e), (a), NULL, __LINE__)
#define TEST_ASSERT_EQUAL_STRING_MESSAGE(e, a, m) UnityAssertEqualString((e), (a), (m), __LINE__)
#define TEST_ASSERT_EQUAL_MEMORY(e, a, n) UnityAssertEqualMemory((e), (a), (uint32_t)(n), NULL, __LINE__)

/* op: 0 less than, 1 less or equal, 2 greater than, 3 greater or equal (actual vs threshold) */
#define TEST_ASSERT_LESS_THAN(t, a) UnityAssertCompare((int64_t)(t), (int64_t)(a), 0, NULL, __LINE__)
#define TEST_ASSERT_LESS_OR_EQUAL(t, a) UnityAssertCompare((int64_t)(t), (int64_t)(a), 1, NULL, __LINE__)
#define TEST_ASSERT_GREATER_THAN(t, a) UnityAssertCompare((int64_t)(t), (int64_t)(a), 2, NULL, __LINE__)
#define TEST_ASSERT_GREATER_OR_EQUAL(t, a) UnityAssertCompare((int64_t)(t), (int64_t)(a), 3, NULL, __LINE__)
#define TEST_ASSERT_LESS_OR_EQUAL_MESSAGE(t, a, m) UnityAssertCompare((int64_t)(t), (int64_t)(a), 1, (m), __LINE__)
#define TEST_ASSERT_GREATER_OR_EQUAL_MESSAGE(t, a, m) UnityAssertCompare((int64_t)(t), (int64_t)(a), 3, (m), __LINE__)

#endif
