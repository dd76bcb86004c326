/* Helpers shared by the firmware tests: a plan.bin builder, an independent
 * double-precision model of the documented motion profile and of the
 * thesis' calibration table (written from docs/plan-format.md, not from
 * the firmware's code), and access to tests/vectors/. */
#ifndef TEST_SUPPORT_H
#define TEST_SUPPORT_H

#include <stdint.h>
#include <stddef.h>
#include <math.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#ifndef PALM_VECTORS_DIR
#define PALM_VECTORS_DIR "tests/vectors"
#endif

/* ---- building plans ---- */
struct pb {
    uint8_t buf[448];
    uint16_t len;
    uint8_t n;
};
void pb_begin(struct pb *p, uint16_t load_phi, int16_t load_beta, uint16_t accel);
void pb_header(struct pb *p, uint8_t flags, uint8_t start, uint8_t goal, uint8_t edges);
void pb_step(struct pb *p, uint8_t kind, uint8_t dwell, uint16_t phi, int16_t beta, uint16_t omega);
/* Writes the step count and the CRC; returns the length. */
uint16_t pb_finish(struct pb *p);
void pb_fix_crc(uint8_t *buf, uint16_t len);
/* A plan with every step kind, trapezoid and triangle profiles, a zero-length
 * step and dwells (the one the tests use when tests/vectors/ is empty). */
uint16_t pb_sample(struct pb *p);
/* The finished (v1) plan in *p rewritten as version 2 (docs/plan-format.md):
 * the steps 28 bytes later, bytes 26..55 with `model` (flag bit 1 set to
 * match), `ranges` (mu lo, hi, e lo, hi in 1e-4, servo left, right in 1e-2
 * deg) and the certificate (NULL: not certified); returns the length. */
struct pb_cert {
    uint32_t trials, successes, seed;
    uint16_t wilson;
    uint8_t engine;
};
uint16_t pb_v2(struct pb *p, uint8_t model, const uint16_t ranges[6], const struct pb_cert *cert);
/* mu 0.1..0.2, e 0..0.3, +-5 deg on each servo */
extern const uint16_t PB_CALIBRATED_RANGES[6];
/* pb_sample as a v2 plan of the calibrated model, not certified */
uint16_t pb_sample_v2(struct pb *p);

/* ---- the reference model (doubles, radians, seconds) ---- */
struct ref_plan {
    double load_phi, load_beta, accel;
    int n;
    struct {
        double phi, beta, omega, dwell;
    } st[52];
};
void ref_from_bytes(const uint8_t *plan, struct ref_plan *rp);
double ref_duration(const struct ref_plan *rp);
/* (phi, beta) at time t of the plan (docs/plan-format.md, "Motion profile"). */
void ref_point(const struct ref_plan *rp, double t, double *phi, double *beta);
/* The thesis' nominal table: left 90 deg -> 1450 us, 180 -> 2250; right 0 -> 1025, 90 -> 1825. */
double ref_pulse_left_us(double psi_left);
double ref_pulse_right_us(double psi_right);

/* ---- vectors ---- */
/* Lists the .bin files of tests/vectors (or of $PALM_VECTORS_DIR); returns how many (paths in names[i], at most max). */
int vec_list(char names[][512], int max);
/* Reads a whole file; returns its length or -1. */
long read_file(const char *path, uint8_t *buf, long max);

#endif
