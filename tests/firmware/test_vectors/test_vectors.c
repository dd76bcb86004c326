/* The shared test vectors (the .bin files of tests/vectors with their .json and .csv, made by
 * the Python side): every plan decodes as its JSON says, and the executor's
 * pulses follow the CSV's trajectory (through the thesis' calibration
 * table) within +-1 us at every sample. With no vectors present the test
 * is IGNORED with the reason, never passed. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unity.h>
#include "errors.h"
#include "exec.h"
#include "fake_hal.h"
#include "hal.h"
#include "plan.h"
#include "settings.h"
#include "test_support.h"

#define MAX_VECTORS 64
static char names[MAX_VECTORS][512];
static int n_vectors;

void setUp(void) { fake_reset(); }
void tearDown(void) {}

static void sibling(const char *bin, const char *ext, char *out)
{
    size_t l = strlen(bin);
    memcpy(out, bin, l - 4);
    strcpy(out + l - 4, ext);
}

static uint8_t json_buf[1 << 17];

/* The vector's JSON (plancc show --json), NUL-terminated; "" if none. */
static const char *read_json(const char *bin)
{
    char path[520];
    long n;
    sibling(bin, ".json", path);
    n = read_file(path, json_buf, (long)sizeof json_buf - 1);
    json_buf[n > 0 ? n : 0] = 0;
    return (const char *)json_buf;
}

/* Does the vector's JSON say the plan must be rejected ("error" key)? */
static int expects_error(const char *bin) { return strstr(read_json(bin), "\"error\"") != NULL; }

/* The "plan_id": "0x..." of the JSON, or -1. */
static long long json_plan_id(const char *bin)
{
    const char *j = read_json(bin), *p = strstr(j, "\"plan_id\"");
    if (!p || !(p = strstr(p, "0x")))
        return -1;
    return strtoll(p + 2, NULL, 16);
}

/* The text after `key` in `j`, or NULL. */
static const char *after(const char *j, const char *key)
{
    const char *p = j ? strstr(j, key) : NULL;
    return p ? p + strlen(key) : NULL;
}

static long json_long(const char *from, const char *key)
{
    const char *p = after(from, key);
    TEST_ASSERT_NOT_NULL_MESSAGE(p, key);
    return strtol(p, NULL, 10);
}

/* The version, the model, the ranges and the certificate plan_read_meta
 * gives agree with the vector's JSON (plancc show --json: the Python
 * decoder's reading of the same bytes). */
static void check_meta_against_json(const char *name, const struct plan_src *src, const struct plan_hdr *h)
{
    const char *j = read_json(name), *p, *u, *c;
    static const char *const models[] = {"null", "\"thesis\"", "\"robust\"", "\"calibrated\""};
    struct plan_meta m;
    int model = -1, i;
    TEST_ASSERT_EQUAL_INT_MESSAGE(json_long(j, "\"version\": "), h->version, name);
    plan_read_meta(src, h, &m);
    p = after(j, "\"model\": ");
    TEST_ASSERT_NOT_NULL_MESSAGE(p, name);
    for (i = 0; i < 4; i++)
        if (strncmp(p, models[i], strlen(models[i])) == 0)
            model = i;
    TEST_ASSERT_EQUAL_INT_MESSAGE(model, m.model, name);
    u = after(j, "\"uncertainty\": ");
    TEST_ASSERT_NOT_NULL_MESSAGE(u, name);
    if (strncmp(u, "null", 4) == 0) {
        for (i = 0; i < 6; i++)
            TEST_ASSERT_EQUAL_INT_MESSAGE(0, m.r[i], name);
    } else {
        static const char *const keys[] = {"\"mu\": [", "\"restitution\": [", "\"servo_error_deg\": ["};
        for (i = 0; i < 3; i++) {
            char *e;
            double lo = strtod(after(u, keys[i]), &e), hi = strtod(e + 1, NULL), scale = i == 2 ? 100.0 : 1e4;
            TEST_ASSERT_EQUAL_INT_MESSAGE(lround(lo * scale), m.r[2 * i], name);
            TEST_ASSERT_EQUAL_INT_MESSAGE(lround(hi * scale), m.r[2 * i + 1], name);
        }
    }
    c = after(j, "\"certificate\": ");
    TEST_ASSERT_NOT_NULL_MESSAGE(c, name);
    if (strncmp(c, "null", 4) == 0) {
        TEST_ASSERT_EQUAL_INT_MESSAGE(0, m.trials, name);
    } else {
        const char *engine = after(c, "\"engine\": ");
        long code = strncmp(engine, "\"native\"", 8) == 0 ? 2 : strncmp(engine, "\"pymunk\"", 8) == 0 ? 1
                                                                                         : strtol(engine, NULL, 10);
        TEST_ASSERT_EQUAL_UINT32_MESSAGE((uint32_t)json_long(c, "\"trials\": "), m.trials, name);
        TEST_ASSERT_EQUAL_UINT32_MESSAGE((uint32_t)json_long(c, "\"successes\": "), m.successes, name);
        TEST_ASSERT_EQUAL_UINT32_MESSAGE((uint32_t)json_long(c, "\"seed\": "), m.seed, name);
        TEST_ASSERT_EQUAL_INT_MESSAGE(lround(strtod(after(c, "\"wilson_lower\": "), NULL) * 1e4), m.wilson, name);
        TEST_ASSERT_EQUAL_INT_MESSAGE(code, m.engine, name);
    }
}

static void test_every_vector_decodes_as_its_json_says(void)
{
    int i;
    if (n_vectors == 0)
        TEST_IGNORE_MESSAGE("no tests/vectors/*.bin (tools/make_vectors.py writes them)");
    for (i = 0; i < n_vectors; i++) {
        uint8_t buf[1024];
        long n = read_file(names[i], buf, sizeof buf);
        struct plan_src src = {buf, 0, (uint16_t)(n < 0 ? 0 : n)};
        struct plan_hdr h;
        uint8_t err;
        TEST_ASSERT_TRUE_MESSAGE(n >= 0, names[i]);
        err = n > 1000 ? E_PLAN_SIZE : plan_decode(&src, &h);
        if (expects_error(names[i]))
            TEST_ASSERT_TRUE_MESSAGE(err != E_OK, names[i]);
        else {
            long long id = json_plan_id(names[i]);
            TEST_ASSERT_EQUAL_INT_MESSAGE(E_OK, err, names[i]);
            if (id >= 0)
                TEST_ASSERT_EQUAL_HEX32_MESSAGE((uint32_t)id, h.id, names[i]);
            check_meta_against_json(names[i], &src, &h);
        }
    }
}

/* CSV columns t, phi, beta, psi_left, psi_right (seconds, radians; degrees
 * are recognised from Lemma 4 holding in degrees). */
struct csv {
    double *t, *psi_l, *psi_r;
    long rows;
};

static int col_index(char *header, const char *want)
{
    int i = 0;
    char *tok = strtok(header, ",\r\n");
    while (tok) {
        while (*tok == ' ')
            tok++;
        if (strncmp(tok, want, strlen(want)) == 0 &&
            (tok[strlen(want)] == '\0' || tok[strlen(want)] == '_' || tok[strlen(want)] == ' '))
            return i;
        tok = strtok(NULL, ",\r\n");
        i++;
    }
    return -1;
}

static int read_csv(const char *path, struct csv *c, char *why)
{
    FILE *f = fopen(path, "r");
    char line[1024], h[1024];
    int it, iphi, ibeta, il, ir;
    long cap = 1024;
    int degrees = -1;
    if (!f) {
        sprintf(why, "no %s", path);
        return 0;
    }
    if (!fgets(line, sizeof line, f)) {
        fclose(f);
        sprintf(why, "%s: empty", path);
        return 0;
    }
    strcpy(h, line); it = col_index(h, "t");
    strcpy(h, line); iphi = col_index(h, "phi");
    strcpy(h, line); ibeta = col_index(h, "beta");
    strcpy(h, line); il = col_index(h, "psi_left");
    strcpy(h, line); ir = col_index(h, "psi_right");
    if (it < 0 || iphi < 0 || ibeta < 0 || il < 0 || ir < 0) {
        fclose(f);
        sprintf(why, "%s: header is not t,phi,beta,psi_left,psi_right", path);
        return 0;
    }
    c->t = malloc(sizeof(double) * (size_t)cap);
    c->psi_l = malloc(sizeof(double) * (size_t)cap);
    c->psi_r = malloc(sizeof(double) * (size_t)cap);
    c->rows = 0;
    while (fgets(line, sizeof line, f)) {
        double v[16];
        int k = 0;
        char *tok = strtok(line, ",\r\n");
        while (tok && k < 16) {
            v[k++] = strtod(tok, NULL);
            tok = strtok(NULL, ",\r\n");
        }
        if (k <= it || k <= iphi || k <= ibeta || k <= il || k <= ir)
            continue;
        if (degrees < 0) {
            double rad = fabs((M_PI + v[iphi]) / 2 + v[ibeta] - v[il]);
            double deg = fabs((180.0 + v[iphi]) / 2 + v[ibeta] - v[il]);
            degrees = deg < rad;
        }
        if (c->rows == cap) {
            cap *= 2;
            c->t = realloc(c->t, sizeof(double) * (size_t)cap);
            c->psi_l = realloc(c->psi_l, sizeof(double) * (size_t)cap);
            c->psi_r = realloc(c->psi_r, sizeof(double) * (size_t)cap);
        }
        c->t[c->rows] = v[it];
        c->psi_l[c->rows] = degrees ? v[il] * M_PI / 180 : v[il];
        c->psi_r[c->rows] = degrees ? v[ir] * M_PI / 180 : v[ir];
        c->rows++;
    }
    fclose(f);
    if (c->rows < 2) {
        sprintf(why, "%s: fewer than two rows", path);
        return 0;
    }
    return 1;
}

/* Both versions are there: the v1 files and their v2 twins (tests/vectors/README.md). */
static void test_the_vectors_have_both_versions(void)
{
    int i, v1 = 0, v2 = 0, certified = 0;
    if (n_vectors == 0)
        TEST_IGNORE_MESSAGE("no tests/vectors/*.bin");
    for (i = 0; i < n_vectors; i++) {
        uint8_t buf[1024];
        long n = read_file(names[i], buf, sizeof buf);
        if (n > 4 && buf[4] == 1)
            v1++;
        if (n > 4 && buf[4] == 2)
            v2++;
        if (n > 56 && buf[4] == 2 && (buf[40] | buf[41] | buf[42] | buf[43]) != 0)
            certified++;
    }
    TEST_ASSERT_TRUE_MESSAGE(v1 >= 3, "fewer than three version 1 vectors");
    TEST_ASSERT_TRUE_MESSAGE(v2 >= 3, "fewer than three version 2 vectors");
    TEST_ASSERT_TRUE_MESSAGE(certified >= 1, "no certified version 2 vector");
}

static void test_executor_follows_every_vector_trajectory(void)
{
    int i, compared = 0;
    char why[600] = "";
    if (n_vectors == 0)
        TEST_IGNORE_MESSAGE("no tests/vectors/*.bin: nothing to compare the executor with");
    for (i = 0; i < n_vectors; i++) {
        uint8_t buf[1024];
        char csvpath[520], msg[700];
        long n = read_file(names[i], buf, sizeof buf), k;
        struct plan_src src = {buf, 0, (uint16_t)n};
        struct plan_hdr h;
        struct settings s;
        struct exec ex;
        struct csv c;
        double dt, worst = 0;
        uint16_t hz;
        if (expects_error(names[i]) || n <= 0 || n > 448 || plan_decode(&src, &h) != E_OK)
            continue;
        sibling(names[i], ".csv", csvpath);
        if (!read_csv(csvpath, &c, why))
            continue;
        dt = c.t[1] - c.t[0];
        hz = (uint16_t)lround(1.0 / dt);
        if (!settings_tick_hz_ok(hz)) {
            sprintf(why, "%s: sample rate %u Hz is not a firmware tick rate", csvpath, hz);
            continue;
        }
        settings_defaults(&s);
        s.tick_hz = hz;
        exec_init(&ex, hz);
        exec_jump(&ex, h.load_phi, h.load_beta, &s);
        exec_run(&ex, &src, &h, 1, &s);
        while (ex.state != EX_RUN)
            exec_tick(&ex, &s);
        for (k = 0; k < c.rows; k++) {
            double el, er;
            if (k > 0)
                exec_tick(&ex, &s);
            el = fabs(fake.pwm[HAL_PWM_LEFT] / 2.0 - ref_pulse_left_us(c.psi_l[k]));
            er = fabs(fake.pwm[HAL_PWM_RIGHT] / 2.0 - ref_pulse_right_us(c.psi_r[k]));
            if (el > worst)
                worst = el;
            if (er > worst)
                worst = er;
        }
        snprintf(msg, sizeof msg, "%s: %ld samples at %u Hz, worst pulse error %.3f us", names[i], c.rows, hz, worst);
        TEST_MESSAGE(msg);
        TEST_ASSERT_TRUE_MESSAGE(worst <= 1.0, msg);
        TEST_ASSERT_TRUE_MESSAGE(ex.state == EX_IDLE, "the executor ran past the CSV's last row");
        free(c.t);
        free(c.psi_l);
        free(c.psi_r);
        compared++;
    }
    if (compared == 0) {
        char m[700];
        snprintf(m, sizeof m, "no vector with a usable .csv (%s)", why[0] ? why : "none found");
        TEST_IGNORE_MESSAGE(m);
    }
}

int main(void)
{
    n_vectors = vec_list(names, MAX_VECTORS);
    UNITY_BEGIN();
    RUN_TEST(test_every_vector_decodes_as_its_json_says);
    RUN_TEST(test_the_vectors_have_both_versions);
    RUN_TEST(test_executor_follows_every_vector_trajectory);
    return UNITY_END();
}
