/* uno_sim: the Arduino Uno firmware (boards/uno, an ATmega328P ELF) in
 * simavr, with its UART on a pseudo-terminal and a log of every edge of
 * OC1A/OC1B (and of the probe pins PB0/PB3, and every transmitted byte)
 * with its CPU cycle count.
 *
 *   uno_sim FIRMWARE.elf [--eeprom FILE] [--log FILE] [--speed X]
 *           [--exit-after-ms N] [--link PATH] [--stack-report] [--profile FILE]
 *           [--eeprom-write-us N] [--start-pin FILE]
 *
 * Prints "pty: /dev/pts/N" on stdout, as boards/host does. --eeprom: the 1 KB
 * EEPROM image, loaded at start (if the file exists) and written back when
 * it changes and at exit: a restart of uno_sim is a power cycle. --speed X:
 * simulated time runs at most X times real time (default 1; 0 = as fast as
 * possible). --stack-report: at exit, print the stack's high-water mark
 * on stderr (the RAM is painted at start; the deepest byte written between
 * the end of .bss and .noinit and RAMEND, scanning up from the bottom). --profile FILE: at exit, write
 * "BYTE_ADDRESS CYCLES" for every instruction executed while PB0 is high
 * (the UNO_PROBE build's fw_tick window; interrupts inside it count too).
 * --eeprom-write-us N: an EEPROM byte write keeps EEPE set for N us (the
 * chip: 3400; simavr 1.6 clears it at once), so the firmware waits as on
 * the chip. --start-pin FILE: drive PD2 (D2, the start input) high while
 * FILE's first byte is '1' (or FILE is missing), low otherwise, looked at
 * every 5 ms of simulated time.
 * Signals: SIGUSR1 is an external reset (the reset pin; on an Uno the USB
 * bridge's DTR when a terminal opens the port): MCUSR = EXTRF, RAM kept.
 * SIGUSR2 makes the firmware stop kicking the watchdog (its WDR
 * instructions become NOPs until the next reset), so simavr's watchdog
 * model resets it: MCUSR = WDRF.
 * The log (text, one event a line; CYCLE counts on over resets):
 *   e CYCLE PIN LEVEL    PIN: 1 = PB1/OC1A/pin 9, 2 = PB2/OC1B/pin 10, 0 = PB0, 3 = PB3;
 *                        22 = PD2 (start input), 24 = PD4 (ready), 25 = PD5 (fault)
 *   u CYCLE BYTE         a byte the firmware wrote to UDR0 (decimal)
 *   w CYCLE ADDR         an EEPROM byte write started
 *   r CYCLE KIND         a reset: external, watchdog (the pins drop; a pulse open at it is cut)
 * simavr 1.6 pitfalls handled here (docs/boards/uno.md): the Timer1 mode-14
 * waveform is repaired, the UART's XON/XOFF is honoured, sleep is a no-op
 * and the run loop is paced with cycle timers. */
#define _XOPEN_SOURCE 700
#define _DEFAULT_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <gelf.h>
#include <libelf.h>
#include <simavr/avr_eeprom.h>
#include <simavr/avr_ioport.h>
#include <simavr/avr_timer.h>
#include <simavr/avr_uart.h>
#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>
#include <simavr/sim_io.h>

#define EE_SIZE 1024
#define FREQ 16000000u

static avr_t *avr;
static avr_cycle_count_t cyc_base; /* cycles before the last reset: avr_reset sets avr->cycle to 0 */
#define NOW() (cyc_base + avr->cycle)
static int pty_fd = -1;
static FILE *logf;
static volatile sig_atomic_t quit, ext_reset, stop_kicking;
static int xon = 1;
static uint8_t inq[4096];
static size_t inq_len;
static uint8_t outq[65536];
static size_t outq_len;

static void on_signal(int s) { (void)s; quit = 1; }
static void on_usr1(int s) { (void)s; ext_reset = 1; }
static void on_usr2(int s) { (void)s; stop_kicking = 1; }

static void pin_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    if (logf)
        fprintf(logf, "e %llu %d %u\n", (unsigned long long)NOW(), (int)(intptr_t)param, value ? 1u : 0u);
}

static void uart_out_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq; (void)param;
    if (logf)
        fprintf(logf, "u %llu %u\n", (unsigned long long)NOW(), value & 0xFFu);
    if (outq_len < sizeof outq)
        outq[outq_len++] = (uint8_t)value;
}

static void xon_hook(struct avr_irq_t *irq, uint32_t value, void *param) { (void)irq; (void)value; (void)param; xon = 1; }
static void xoff_hook(struct avr_irq_t *irq, uint32_t value, void *param) { (void)irq; (void)value; (void)param; xon = 0; }

static void no_sleep(avr_t *a, avr_cycle_count_t howlong) { (void)a; (void)howlong; }

static avr_cycle_count_t stop_timer(avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)a; (void)when; (void)param;
    return 0;
}

/* simavr 1.6: mode 14 (fast PWM, TOP = ICR1) has the wrong waveform kind */
static void fix_timer1(void)
{
    avr_io_t *io;
    for (io = avr->io_port; io; io = io->next) {
        if (io->kind && !strcmp(io->kind, "timer")) {
            avr_timer_t *t = (avr_timer_t *)io;
            if (t->name == '1')
                t->wgm_op[14] = (avr_timer_wgm_t)AVR_TIMER_WGM_ICFASTPWM();
        }
    }
}

/* ---- EEPROM write time (--eeprom-write-us) ---- */
#define EECR_ADDR 0x3F /* data address of EECR */
#define EEPE_BIT 0x02u
#define EEMPE_BIT 0x04u
static avr_io_write_t ee_write_orig;
static void *ee_write_param;
static uint32_t ee_write_us;
static int ee_busy;

static avr_cycle_count_t ee_write_done(avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)when; (void)param;
    a->data[EECR_ADDR] &= (uint8_t)~EEPE_BIT;
    ee_busy = 0;
    return 0;
}

static void ee_write_hook(avr_t *a, avr_io_addr_t addr, uint8_t v, void *param)
{
    int write = (a->data[EECR_ADDR] & EEMPE_BIT) && (v & EEPE_BIT);
    (void)param;
    if (write && logf)
        fprintf(logf, "w %llu %u\n", (unsigned long long)NOW(), a->data[0x41] | (a->data[0x42] << 8));
    ee_write_orig(a, addr, v, ee_write_param);
    if (write && ee_write_us) {
        /* the chip keeps EEPE set until the byte is programmed */
        a->data[EECR_ADDR] |= EEPE_BIT;
        ee_busy = 1;
        avr_cycle_timer_register_usec(a, ee_write_us, ee_write_done, NULL);
    }
}

static void hook_eeprom(void)
{
    int i = AVR_DATA_TO_IO(EECR_ADDR);
    ee_write_orig = avr->io[i].w.c;
    ee_write_param = avr->io[i].w.param;
    avr->io[i].w.c = ee_write_hook;
    avr->io[i].w.param = NULL;
}

/* ---- the watchdog (SIGUSR2): WDR (0x95A8) as NOP until the next reset ---- */
static uint32_t wdr_at[256];
static int n_wdr;

static void wdr_off(void)
{
    uint32_t a;
    n_wdr = 0;
    for (a = 0; a + 1 < avr->codeend && n_wdr < 256; a += 2)
        if (avr->flash[a] == 0xA8 && avr->flash[a + 1] == 0x95) {
            avr->flash[a] = avr->flash[a + 1] = 0;
            wdr_at[n_wdr++] = a;
        }
}

static void wdr_on(void)
{
    while (n_wdr > 0) {
        uint32_t a = wdr_at[--n_wdr];
        avr->flash[a] = 0xA8;
        avr->flash[a + 1] = 0x95;
    }
}

static void uart_setup(void);

/* avr_reset calls avr->reset (the core's own): wrapped to see every reset,
 * ours and the watchdog's (simavr 1.6 keeps avr->cycle over it; later
 * versions set it to 0: cyc_base keeps the log's count going either way). */
static void (*core_reset)(avr_t *);
static volatile int reset_seen;
static avr_cycle_count_t cycle_at_reset;
static void reset_hook(avr_t *a)
{
    cycle_at_reset = a->cycle;
    if (core_reset)
        core_reset(a);
    reset_seen = 1;
}

/* After avr_reset (ours or the watchdog's): the harness's repairs again,
 * the flash as loaded, the log told. */
static void after_reset(const char *kind)
{
    reset_seen = 0;
    if (avr->cycle < cycle_at_reset)
        cyc_base += cycle_at_reset;
    ee_busy = 0;
    wdr_on();
    fix_timer1();
    uart_setup();
    if (logf)
        fprintf(logf, "r %llu %s\n", (unsigned long long)NOW(), kind);
}

/* The size of the ELF's .noinit section (variables kept over a reset, after
 * .bss): not stack, for --stack-report. */
static int noinit_size(const char *path)
{
    int fd = open(path, O_RDONLY), size = 0;
    Elf *e;
    Elf_Scn *scn = NULL;
    size_t shstr;
    if (fd < 0)
        return 0;
    elf_version(EV_CURRENT);
    e = elf_begin(fd, ELF_C_READ, NULL);
    if (e && elf_getshdrstrndx(e, &shstr) == 0) {
        while ((scn = elf_nextscn(e, scn)) != NULL) {
            GElf_Shdr sh;
            const char *name;
            if (gelf_getshdr(scn, &sh) && (name = elf_strptr(e, shstr, sh.sh_name)) && !strcmp(name, ".noinit"))
                size = (int)sh.sh_size;
        }
    }
    if (e)
        elf_end(e);
    close(fd);
    return size;
}

static uint8_t ee_shadow[EE_SIZE];

/* the UART's default flags poll-sleep and echo to stdio: off (again after a reset) */
static void uart_setup(void)
{
    uint32_t f = 0;
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &f);
}

static void ee_get(uint8_t *buf)
{
    avr_eeprom_desc_t d = {.ee = buf, .offset = 0, .size = EE_SIZE};
    avr_ioctl(avr, AVR_IOCTL_EEPROM_GET, &d);
    /* GET points d.ee at simavr's own buffer */
    if (d.ee != buf)
        memcpy(buf, d.ee, EE_SIZE);
}

static void ee_save(const char *path)
{
    uint8_t cur[EE_SIZE];
    FILE *f;
    if (!path)
        return;
    ee_get(cur);
    if (!memcmp(cur, ee_shadow, EE_SIZE))
        return;
    memcpy(ee_shadow, cur, EE_SIZE);
    f = fopen(path, "wb");
    if (!f || fwrite(cur, 1, EE_SIZE, f) != EE_SIZE)
        perror("uno_sim: eeprom");
    if (f)
        fclose(f);
}

static double wall(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static int open_pty(const char *link_path)
{
    int m = posix_openpt(O_RDWR | O_NOCTTY), s;
    struct termios t;
    const char *name;
    if (m < 0 || grantpt(m) || unlockpt(m) || !(name = ptsname(m))) {
        perror("uno_sim: pty");
        exit(2);
    }
    s = open(name, O_RDWR | O_NOCTTY); /* kept open: no EOF/EIO when a client closes */
    if (s < 0 || tcgetattr(s, &t)) {
        perror("uno_sim: pty slave");
        exit(2);
    }
    cfmakeraw(&t);
    cfsetispeed(&t, B115200);
    cfsetospeed(&t, B115200);
    tcsetattr(s, TCSANOW, &t);
    if (link_path) {
        unlink(link_path);
        if (symlink(name, link_path))
            perror("uno_sim: symlink");
    }
    printf("pty: %s\n", name);
    fflush(stdout);
    fcntl(m, F_SETFL, fcntl(m, F_GETFL) | O_NONBLOCK);
    return m;
}

int main(int argc, char **argv)
{
    const char *elf = NULL, *eeprom = NULL, *log_path = NULL, *link_path = NULL;
    double speed = 1.0;
    long long exit_after_ms = -1;
    int stack_report = 0;
    const char *profile_path = NULL, *start_pin = NULL;
    static uint64_t prof[16384]; /* cycles per flash word while PB0 (the tick probe) is high */
    elf_firmware_t fw;
    int i;
    double t0;
    avr_irq_t *irq;
    uint32_t flags = 0;

    memset(&fw, 0, sizeof fw);
    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (v && !strcmp(a, "--eeprom")) { eeprom = v; i++; }
        else if (v && !strcmp(a, "--log")) { log_path = v; i++; }
        else if (v && !strcmp(a, "--speed")) { speed = atof(v); i++; }
        else if (v && !strcmp(a, "--link")) { link_path = v; i++; }
        else if (v && !strcmp(a, "--exit-after-ms")) { exit_after_ms = atoll(v); i++; }
        else if (!strcmp(a, "--stack-report")) stack_report = 1;
        else if (v && !strcmp(a, "--profile")) { profile_path = v; i++; }
        else if (v && !strcmp(a, "--eeprom-write-us")) { ee_write_us = (uint32_t)atol(v); i++; }
        else if (v && !strcmp(a, "--start-pin")) { start_pin = v; i++; }
        else if (a[0] != '-' && !elf) elf = a;
        else {
            fprintf(stderr, "usage: uno_sim FIRMWARE.elf [--eeprom FILE] [--log FILE] [--speed X] "
                            "[--exit-after-ms N] [--link PATH] [--stack-report] [--profile FILE] "
                            "[--eeprom-write-us N] [--start-pin FILE]\n");
            return 2;
        }
    }
    if (!elf) {
        fprintf(stderr, "uno_sim: no firmware ELF given\n");
        return 2;
    }
    if (elf_read_firmware(elf, &fw)) {
        fprintf(stderr, "uno_sim: cannot read %s\n", elf);
        return 2;
    }
    avr = avr_make_mcu_by_name("atmega328p");
    if (!avr) {
        fprintf(stderr, "uno_sim: no atmega328p in simavr\n");
        return 2;
    }
    avr_init(avr);
    avr->frequency = FREQ;
    avr->log = 0;
    avr_load_firmware(avr, &fw);
    avr->frequency = FREQ;
    avr->sleep = no_sleep;
    fix_timer1();
    /* paint the RAM: the stack's high-water mark is where the paint ends */
    memset(avr->data + 0x100, 0xAA, (size_t)(avr->ramend - 0x100 + 1));

    memset(ee_shadow, 0xFF, sizeof ee_shadow);
    if (eeprom) {
        FILE *f = fopen(eeprom, "rb");
        if (f) {
            uint8_t buf[EE_SIZE];
            size_t n = fread(buf, 1, EE_SIZE, f);
            fclose(f);
            if (n == EE_SIZE) {
                avr_eeprom_desc_t d = {.ee = buf, .offset = 0, .size = EE_SIZE};
                avr_ioctl(avr, AVR_IOCTL_EEPROM_SET, &d); /* returns -1 even on success */
                memcpy(ee_shadow, buf, EE_SIZE);
            }
        } else {
            ee_get(ee_shadow);
            memset(ee_shadow, 0, sizeof ee_shadow); /* force the first save */
        }
    }
    if (log_path) {
        logf = fopen(log_path, "w");
        if (!logf) {
            perror(log_path);
            return 2;
        }
        setvbuf(logf, NULL, _IOFBF, 1 << 16);
    }

    (void)flags;
    uart_setup();
    hook_eeprom();
    core_reset = avr->reset;
    avr->reset = reset_hook;
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), uart_out_hook, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON), xon_hook, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF), xoff_hook, NULL);
    irq = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    for (i = 0; i < 4; i++)
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), i), pin_hook, (void *)(intptr_t)i);
    for (i = 2; i <= 5; i++)
        if (i != 3)
            avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('D'), i), pin_hook,
                                    (void *)(intptr_t)(20 + i));

    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    signal(SIGUSR1, on_usr1);
    signal(SIGUSR2, on_usr2);
    signal(SIGPIPE, SIG_IGN);
    pty_fd = open_pty(link_path);

    t0 = wall();
    {
        const avr_cycle_count_t slice = FREQ / 2000u; /* 0.5 ms of simulated time per step */
        double last_ee = t0;
        avr_cycle_count_t next_pin = 0;
        int pin_level = -1;
        avr_irq_t *pd2 = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('D'), 2);
        while (!quit) {
            avr_cycle_count_t target = avr->cycle + slice;
            int st = cpu_Running;
            ssize_t n;
            double now;
            if (ext_reset) {
                ext_reset = 0;
                avr_reset(avr); /* I/O registers cleared, RAM kept */
                avr_regbit_set(avr, avr->reset_flags.extrf);
                after_reset("external");
                pin_level = -1;
                target = avr->cycle + slice;
            }
            if (stop_kicking) {
                stop_kicking = 0;
                wdr_off();
            }
            if (start_pin && NOW() >= next_pin) {
                FILE *f = fopen(start_pin, "rb");
                int c = f ? fgetc(f) : '1', lvl = c == '1';
                if (f)
                    fclose(f);
                if (lvl != pin_level) {
                    pin_level = lvl;
                    avr_raise_irq(pd2, (uint32_t)lvl);
                }
                next_pin = NOW() + FREQ / 200u;
            }
            /* input from the pty, fed while the UART's FIFO says XON */
            if (inq_len < sizeof inq) {
                n = read(pty_fd, inq + inq_len, sizeof inq - inq_len);
                if (n > 0)
                    inq_len += (size_t)n;
            }
            while (inq_len && xon) {
                uint8_t b = inq[0];
                memmove(inq, inq + 1, --inq_len);
                avr_raise_irq(irq, b);
            }
            avr_cycle_timer_register(avr, target - avr->cycle, stop_timer, NULL);
            while (avr->cycle < target) {
                avr_flashaddr_t pc = avr->pc;
                avr_cycle_count_t c = avr->cycle;
                int probe = profile_path && (avr->data[0x25] & 1u); /* PORTB bit 0 */
                st = avr_run(avr);
                if (reset_seen) {
                    /* the watchdog reset the core */
                    after_reset("watchdog");
                    pin_level = -1;
                    break;
                }
                if (probe && pc / 2 < 16384)
                    prof[pc / 2] += avr->cycle - c;
                if (st == cpu_Done || st == cpu_Crashed)
                    break;
            }
            if (st == cpu_Done || st == cpu_Crashed) {
                fprintf(stderr, "uno_sim: the core stopped (%s) at cycle %llu\n", st == cpu_Done ? "done" : "crashed",
                        (unsigned long long)NOW());
                break;
            }
            if (outq_len) {
                n = write(pty_fd, outq, outq_len);
                if (n > 0) {
                    memmove(outq, outq + n, outq_len - (size_t)n);
                    outq_len -= (size_t)n;
                }
            }
            now = wall();
            if (speed > 0) {
                double sim_s = (double)NOW() / FREQ;
                double ahead = sim_s / speed - (now - t0);
                if (ahead > 0.002)
                    usleep((useconds_t)(ahead * 1e6));
            }
            if (now - last_ee > 0.05) {
                ee_save(eeprom);
                if (logf)
                    fflush(logf);
                last_ee = now;
            }
            if (exit_after_ms >= 0 && NOW() >= (avr_cycle_count_t)exit_after_ms * (FREQ / 1000u))
                break;
        }
    }
    ee_save(eeprom);
    if (logf)
        fclose(logf);
    if (profile_path) {
        FILE *f = fopen(profile_path, "w");
        unsigned w;
        for (w = 0; f && w < 16384; w++)
            if (prof[w])
                fprintf(f, "%u %llu\n", w * 2u, (unsigned long long)prof[w]);
        if (f)
            fclose(f);
    }
    if (stack_report) {
        /* The free area runs from the end of .data + .bss up to RAMEND; the
         * stack grows down into it from RAMEND (no heap). Scanning up from
         * the area's bottom, the first byte that is not the paint is the
         * deepest the stack reached (a stack byte that happened to be
         * written as 0xAA would count as untouched: under by that much at
         * most). A run of untouched bytes inside a deep frame (main's
         * locals, with -flto) does not end the scan, as it would scanning
         * down from RAMEND. */
        int a, lowest = avr->ramend + 1;
        int bottom = 0x100 + (int)fw.datasize + (int)fw.bsssize + noinit_size(elf);
        for (a = bottom; a <= avr->ramend; a++)
            if (avr->data[a] != 0xAA) {
                lowest = a;
                break;
            }
        fprintf(stderr, "uno_sim: stack high-water %d bytes (RAMEND 0x%X, lowest touched 0x%X, "
                "%d bytes never touched above the end of .bss and .noinit, 0x%X)\n",
                avr->ramend - lowest + 1, avr->ramend, lowest, lowest - bottom, bottom);
    }
    return 0;
}
