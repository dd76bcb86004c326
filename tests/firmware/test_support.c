#include "test_support.h"
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "crc.h"

static void put16(uint8_t *b, uint16_t v)
{
    b[0] = (uint8_t)v;
    b[1] = (uint8_t)(v >> 8);
}

void pb_begin(struct pb *p, uint16_t load_phi, int16_t load_beta, uint16_t accel)
{
    memset(p, 0, sizeof *p);
    memcpy(p->buf, "PALM", 4);
    p->buf[4] = 1;
    p->buf[5] = 0;
    p->buf[7] = 0; /* start */
    p->buf[8] = 4; /* goal */
    p->buf[9] = 5; /* edges */
    put16(p->buf + 10, 2000);
    put16(p->buf + 12, 5000);
    put16(p->buf + 14, load_phi);
    put16(p->buf + 16, (uint16_t)load_beta);
    put16(p->buf + 18, accel);
    p->buf[20] = 0x78;
    p->buf[21] = 0x56;
    p->buf[22] = 0x34;
    p->buf[23] = 0x12;
    put16(p->buf + 24, 150);
}

void pb_header(struct pb *p, uint8_t flags, uint8_t start, uint8_t goal, uint8_t edges)
{
    p->buf[5] = flags;
    p->buf[7] = start;
    p->buf[8] = goal;
    p->buf[9] = edges;
}

void pb_step(struct pb *p, uint8_t kind, uint8_t dwell, uint16_t phi, int16_t beta, uint16_t omega)
{
    uint8_t *s = p->buf + 28 + 8 * p->n;
    s[0] = kind;
    s[1] = dwell;
    put16(s + 2, phi);
    put16(s + 4, (uint16_t)beta);
    put16(s + 6, omega);
    p->n++;
}

void pb_fix_crc(uint8_t *buf, uint16_t len)
{
    uint32_t c = crc32_buf(buf, (uint16_t)(len - 4));
    buf[len - 4] = (uint8_t)c;
    buf[len - 3] = (uint8_t)(c >> 8);
    buf[len - 2] = (uint8_t)(c >> 16);
    buf[len - 1] = (uint8_t)(c >> 24);
}

uint16_t pb_finish(struct pb *p)
{
    p->buf[6] = p->n;
    p->len = (uint16_t)(32 + 8 * p->n);
    pb_fix_crc(p->buf, p->len);
    return p->len;
}

uint16_t pb_sample(struct pb *p)
{
    pb_begin(p, 15708, 0, 2000);                /* load at phi 90 deg, accel 2 rad/s^2 */
    pb_step(p, 5, 10, 10472, 0, 500);           /* MOVE to phi 60 deg: trapezoid */
    pb_step(p, 1, 25, 10472, -10472, 500);      /* TILT_CW: right palm horizontal */
    pb_step(p, 2, 25, 10472, 10472, 400);       /* TILT_CCW: left palm horizontal */
    pb_step(p, 3, 5, 8000, 11708, 300);         /* SQUEEZE_HOLD_LEFT: psi_L stays pi */
    pb_step(p, 4, 0, 7000, 11208, 300);         /* SQUEEZE_HOLD_RIGHT */
    pb_step(p, 5, 3, 7000, 11208, 300);         /* zero length: only its dwell */
    pb_step(p, 5, 0, 7100, 11150, 1000);        /* short: triangle profile */
    pb_step(p, 5, 0, 15708, 0, 1000);           /* back to the loading pose */
    return pb_finish(p);
}

static void put32(uint8_t *b, uint32_t v)
{
    put16(b, (uint16_t)v);
    put16(b + 2, (uint16_t)(v >> 16));
}

/* docs/plan-format.md, "Layout, version 2": bytes 26..55, then the steps */
uint16_t pb_v2(struct pb *p, uint8_t model, const uint16_t ranges[6], const struct pb_cert *cert)
{
    int i;
    uint8_t *m = p->buf + 26;
    memmove(p->buf + 56, p->buf + 28, (size_t)(8 * p->n));
    memset(m, 0, 30);
    p->buf[4] = 2;
    if (model == 1)
        p->buf[5] |= 0x02;
    else
        p->buf[5] &= (uint8_t)~0x02;
    m[0] = model;
    for (i = 0; i < 6; i++)
        put16(m + 2 + 2 * i, ranges[i]);
    if (cert) {
        put32(p->buf + 40, cert->trials);
        put32(p->buf + 44, cert->successes);
        put16(p->buf + 48, cert->wilson);
        p->buf[50] = cert->engine;
        put32(p->buf + 52, cert->seed);
    }
    p->len = (uint16_t)(60 + 8 * p->n);
    pb_fix_crc(p->buf, p->len);
    return p->len;
}

const uint16_t PB_CALIBRATED_RANGES[6] = {1000, 2000, 0, 3000, 500, 500};

uint16_t pb_sample_v2(struct pb *p)
{
    pb_sample(p);
    return pb_v2(p, 3, PB_CALIBRATED_RANGES, NULL);
}

/* ---- reference model ---- */

static uint16_t get16(const uint8_t *b) { return (uint16_t)(b[0] | (b[1] << 8)); }

void ref_from_bytes(const uint8_t *plan, struct ref_plan *rp)
{
    int i;
    rp->load_phi = get16(plan + 14) * 1e-4;
    rp->load_beta = (int16_t)get16(plan + 16) * 1e-4;
    rp->accel = get16(plan + 18) * 1e-3;
    rp->n = plan[6];
    for (i = 0; i < rp->n && i < 52; i++) {
        const uint8_t *s = plan + (plan[4] == 2 ? 56 : 28) + 8 * i;
        rp->st[i].dwell = s[1] * 0.020;
        rp->st[i].phi = get16(s + 2) * 1e-4;
        rp->st[i].beta = (int16_t)get16(s + 4) * 1e-4;
        rp->st[i].omega = get16(s + 6) * 1e-3;
    }
}

static double seg_len(double dphi, double dbeta)
{
    double l = fabs(dphi / 2 + dbeta), r = fabs(-dphi / 2 + dbeta);
    return l > r ? l : r;
}

static double seg_time(double d, double v, double a)
{
    if (d <= 0)
        return 0;
    if (d >= v * v / a)
        return d / v + v / a;
    return 2 * sqrt(d / a);
}

static double seg_s(double d, double v, double a, double t)
{
    double T = seg_time(d, v, a), ta;
    if (t >= T)
        return d;
    if (d >= v * v / a) {
        ta = v / a;
        if (t < ta)
            return a * t * t / 2;
        if (t < T - ta)
            return a * ta * ta / 2 + v * (t - ta);
        return d - a * (T - t) * (T - t) / 2;
    }
    ta = T / 2;
    if (t < ta)
        return a * t * t / 2;
    return d - a * (T - t) * (T - t) / 2;
}

double ref_duration(const struct ref_plan *rp)
{
    double phi = rp->load_phi, beta = rp->load_beta, t = 0;
    int i;
    for (i = 0; i < rp->n; i++) {
        t += seg_time(seg_len(rp->st[i].phi - phi, rp->st[i].beta - beta), rp->st[i].omega, rp->accel) +
             rp->st[i].dwell;
        phi = rp->st[i].phi;
        beta = rp->st[i].beta;
    }
    return t;
}

void ref_point(const struct ref_plan *rp, double t, double *phi_out, double *beta_out)
{
    double phi = rp->load_phi, beta = rp->load_beta;
    int i;
    for (i = 0; i < rp->n; i++) {
        double dphi = rp->st[i].phi - phi, dbeta = rp->st[i].beta - beta;
        double d = seg_len(dphi, dbeta);
        double T = seg_time(d, rp->st[i].omega, rp->accel);
        if (t < T + rp->st[i].dwell) {
            double u = d > 0 ? seg_s(d, rp->st[i].omega, rp->accel, t) / d : 0;
            if (t >= T)
                u = 1;
            *phi_out = phi + u * dphi;
            *beta_out = beta + u * dbeta;
            return;
        }
        t -= T + rp->st[i].dwell;
        phi = rp->st[i].phi;
        beta = rp->st[i].beta;
    }
    *phi_out = phi;
    *beta_out = beta;
}

double ref_pulse_left_us(double psi) { return 1450.0 + (psi - M_PI / 2) * (2250.0 - 1450.0) / (M_PI / 2); }
double ref_pulse_right_us(double psi) { return 1025.0 + psi * (1825.0 - 1025.0) / (M_PI / 2); }

/* ---- vectors ---- */

static int cmp_names(const void *a, const void *b) { return strcmp((const char *)a, (const char *)b); }

int vec_list(char names[][512], int max)
{
    const char *dir = getenv("PALM_VECTORS_DIR") ? getenv("PALM_VECTORS_DIR") : PALM_VECTORS_DIR;
    DIR *d = opendir(dir);
    struct dirent *e;
    int n = 0;
    if (!d)
        return 0;
    while ((e = readdir(d)) != NULL && n < max) {
        size_t l = strlen(e->d_name);
        if (l > 4 && strcmp(e->d_name + l - 4, ".bin") == 0) {
            snprintf(names[n], 512, "%s/%s", dir, e->d_name);
            n++;
        }
    }
    closedir(d);
    qsort(names, (size_t)n, 512, cmp_names);
    return n;
}

long read_file(const char *path, uint8_t *buf, long max)
{
    FILE *f = fopen(path, "rb");
    long n;
    if (!f)
        return -1;
    n = (long)fread(buf, 1, (size_t)max, f);
    fclose(f);
    return n;
}
