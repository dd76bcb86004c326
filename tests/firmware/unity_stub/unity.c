/* The stand-in's runner (see unity.h): Unity's output format, setjmp to
 * stop a test at its first failed assertion, as Unity does. */
#include "unity.h"
#include <inttypes.h>
#include <setjmp.h>
#include <stdio.h>

static struct {
    const char *file;
    const char *test;
    int tests, failures, ignored;
    int current_failed, current_ignored;
    jmp_buf abort_frame;
} U;

void UnityBegin(const char *file)
{
    U.file = file;
    U.tests = U.failures = U.ignored = 0;
}

int UnityEnd(void)
{
    printf("\n-----------------------\n%d Tests %d Failures %d Ignored\n%s\n", U.tests, U.failures, U.ignored,
           U.failures ? "FAIL" : "OK");
    fflush(stdout);
    return U.failures;
}

void UnityDefaultTestRun(void (*fn)(void), const char *name, int line)
{
    U.test = name;
    U.current_failed = U.current_ignored = 0;
    U.tests++;
    if (setjmp(U.abort_frame) == 0) {
        setUp();
        fn();
    }
    if (setjmp(U.abort_frame) == 0)
        tearDown();
    if (U.current_failed)
        U.failures++;
    else if (U.current_ignored)
        U.ignored++;
    else
        printf("%s:%d:%s:PASS\n", U.file, line, name);
    fflush(stdout);
}

static void stop(void) { longjmp(U.abort_frame, 1); }

void UnityFail(const char *msg, int line)
{
    printf("%s:%d:%s:FAIL%s%s\n", U.file, line, U.test, msg ? ": " : "", msg ? msg : "");
    U.current_failed = 1;
    stop();
}

void UnityIgnore(const char *msg, int line)
{
    printf("%s:%d:%s:IGNORE%s%s\n", U.file, line, U.test, msg ? ": " : "", msg ? msg : "");
    U.current_ignored = 1;
    stop();
}

void UnityMessage(const char *msg, int line) { printf("%s:%d:%s:INFO: %s\n", U.file, line, U.test, msg); }

static void fail_numbers(const char *what, int64_t e, int64_t a, const char *msg, int line, int hex)
{
    char buf[200];
    if (hex)
        snprintf(buf, sizeof buf, "%sExpected 0x%08" PRIX64 " Was 0x%08" PRIX64 "%s%s", what, (uint64_t)e,
                 (uint64_t)a, msg ? ". " : "", msg ? msg : "");
    else
        snprintf(buf, sizeof buf, "%sExpected %" PRId64 " Was %" PRId64 "%s%s", what, e, a, msg ? ". " : "",
                 msg ? msg : "");
    UnityFail(buf, line);
}

void UnityAssertEqualNumber(int64_t expected, int64_t actual, const char *msg, int line, int hex)
{
    if (expected != actual)
        fail_numbers("", expected, actual, msg, line, hex);
}

void UnityAssertWithin(uint64_t delta, int64_t expected, int64_t actual, const char *msg, int line)
{
    int64_t d = actual - expected;
    if (d < 0)
        d = -d;
    if ((uint64_t)d > delta) {
        char what[48];
        snprintf(what, sizeof what, "Values Not Within Delta %" PRIu64 " ", delta);
        fail_numbers(what, expected, actual, msg, line, 0);
    }
}

void UnityAssertEqualString(const char *expected, const char *actual, const char *msg, int line)
{
    if (!expected || !actual || strcmp(expected, actual) != 0) {
        char buf[400];
        snprintf(buf, sizeof buf, "Expected '%s' Was '%s'%s%s", expected ? expected : "(null)",
                 actual ? actual : "(null)", msg ? ". " : "", msg ? msg : "");
        UnityFail(buf, line);
    }
}

void UnityAssertEqualMemory(const void *expected, const void *actual, uint32_t len, const char *msg, int line)
{
    const uint8_t *e = expected, *a = actual;
    uint32_t i;
    for (i = 0; i < len; i++) {
        if (e[i] != a[i]) {
            char buf[160];
            snprintf(buf, sizeof buf, "Memory Mismatch at byte %u: Expected 0x%02X Was 0x%02X%s%s", (unsigned)i, e[i],
                     a[i], msg ? ". " : "", msg ? msg : "");
            UnityFail(buf, line);
        }
    }
}

void UnityAssertCompare(int64_t threshold, int64_t actual, int op, const char *msg, int line)
{
    static const char *const names[] = {"less than", "less than or equal to", "greater than",
                                        "greater than or equal to"};
    int ok = op == 0 ? actual < threshold : op == 1 ? actual <= threshold : op == 2 ? actual > threshold
                                                                                    : actual >= threshold;
    if (!ok) {
        char buf[200];
        snprintf(buf, sizeof buf, "Expected %s %" PRId64 " Was %" PRId64 "%s%s", names[op], threshold, actual,
                 msg ? ". " : "", msg ? msg : "");
        UnityFail(buf, line);
    }
}
