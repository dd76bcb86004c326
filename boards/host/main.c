/* boards/host: the firmware core built for Linux. Serial on a
 * pseudo-terminal (its path is printed on stdout) or on stdin/stdout,
 * storage in a file, servo outputs logged as CSV, real-time or fast ticks.
 * See boards/host/README.md.
 *
 * `pio test -e native` compiles the src filter of env:native, this file
 * included, with the tests, which bring their own fake HAL
 * (tests/firmware/fake_hal.c): the whole file is left out there. */
#ifndef PIO_UNIT_TESTING
#define _XOPEN_SOURCE 700
#define _DEFAULT_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "fw.h"
#include "hal.h"
#include "store.h"

#define STORAGE_SIZE 1024u

static struct fw g_fw;

static struct {
    int ser_in, ser_out;      /* serial file descriptors */
    int storage_fd;
    uint8_t storage[STORAGE_SIZE];
    long power_cut_after;     /* storage byte writes before the power fails; -1: never */
    int power_cut_garbage;    /* the write at the cut leaves 0xFF instead of nothing */
    long writes;
    FILE *log;
    uint16_t pwm[2];
    uint16_t tick_hz;
    uint64_t sim_us;          /* time of the ticks so far */
    int fast;
    long long exit_after_ms;
    int watchdog_s;
    int late_ticks;           /* report ticks that ran late (fw_tick_late) */
    int in_backlog;           /* ... once per backlog */
    int packet;               /* the pty master in packet mode (TIOCPKT) */
    uint8_t reset_cause;      /* FW_RESET_* for hal_reset_cause */
    uint8_t moving;           /* the marker: something moved at the last look (kept over an in-process reset) */
    const char *line_in;      /* the start input: a file whose first byte is '1' (high) or else low */
    FILE *line_log;           /* the outputs: t_ms,ready,fault at every change */
} H;

static volatile sig_atomic_t g_quit, g_reset;

static void on_signal(int sig)
{
    (void)sig;
    g_quit = 1;
}

/* SIGUSR1: the reset pin (a button, or DTR when a terminal opens an Uno's
 * port): the core starts again in this process, the storage kept. */
static void on_reset(int sig)
{
    (void)sig;
    g_reset = 1;
}

static void on_watchdog(int sig)
{
    static const char msg[] = "palmorient-host: watchdog: the core was stuck, reset\n";
    (void)sig;
    if (write(2, msg, sizeof msg - 1)) {
    }
    _exit(3);
}

/* ---- the HAL ------------------------------------------------------------ */

void hal_pwm_write(uint8_t channel, uint16_t half_us)
{
    if (channel < 2)
        H.pwm[channel] = half_us;
}

void hal_serial_write(const uint8_t *data, uint8_t len)
{
    while (len) {
        ssize_t n = write(H.ser_out, data, len);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            if (errno == EAGAIN) {
                struct pollfd p = {H.ser_out, POLLOUT, 0};
                poll(&p, 1, 100);
                continue;
            }
            return; /* nobody listening: the bytes go nowhere, as on a wire */
        }
        data += n;
        len = (uint8_t)(len - n);
    }
}

uint16_t hal_storage_size(void) { return STORAGE_SIZE; }

uint8_t hal_storage_read(uint16_t addr) { return addr < STORAGE_SIZE ? H.storage[addr] : 0xFF; }

void hal_storage_write(uint16_t addr, uint8_t value)
{
    if (addr >= STORAGE_SIZE)
        return;
    if (H.power_cut_after >= 0 && H.writes >= H.power_cut_after) {
        if (H.power_cut_garbage) {
            H.storage[addr] = 0xFF;
            if (pwrite(H.storage_fd, &H.storage[addr], 1, addr) != 1) {
            }
        }
        fprintf(stderr, "palmorient-host: power cut at storage write %ld (address %u)\n", H.writes, addr);
        if (H.log)
            fflush(H.log);
        _exit(75);
    }
    H.writes++;
    H.storage[addr] = value;
    if (pwrite(H.storage_fd, &value, 1, addr) != 1)
        perror("palmorient-host: storage write");
}

void hal_tick_set_rate(uint16_t hz) { H.tick_hz = hz; }

void hal_watchdog_kick(void)
{
    if (H.watchdog_s > 0)
        alarm((unsigned)H.watchdog_s);
}

uint8_t hal_reset_cause(void)
{
    return (uint8_t)(H.reset_cause | (H.reset_cause != FW_RESET_POWER_ON && H.moving ? FW_RESET_MOVING : 0u));
}

uint8_t hal_line_start(void)
{
    char c = 0;
    int fd;
    if (!H.line_in)
        return 0;
    fd = open(H.line_in, O_RDONLY);
    if (fd >= 0) {
        if (read(fd, &c, 1) != 1)
            c = 0;
        close(fd);
    }
    return c == '1';
}

void hal_line_outputs(uint8_t ready, uint8_t fault)
{
    if (!H.line_log)
        return;
    fprintf(H.line_log, "%llu.%03llu,%u,%u\n", (unsigned long long)(H.sim_us / 1000u),
            (unsigned long long)(H.sim_us % 1000u), ready, fault);
    fflush(H.line_log);
}

/* ---- set-up ------------------------------------------------------------- */

static void usage(FILE *f)
{
    fprintf(f,
            "usage: palmorient-host [--pty | --stdio] [--link PATH] [--storage FILE] [--log FILE.csv]\n"
            "                       [--fast] [--exit-after-ms N] [--power-cut-after N [--power-cut-garbage]]\n"
            "                       [--late-ticks] [--line-in FILE] [--line-log FILE.csv]\n"
            "  --pty             serial on a new pseudo-terminal; prints 'pty: /dev/pts/N' (default)\n"
            "  --stdio           serial on stdin/stdout (messages go to stderr)\n"
            "  --link PATH       also make PATH a symlink to the pseudo-terminal\n"
            "  --storage FILE    EEPROM image (created, 1024 bytes of 0xFF; default palmorient-storage.bin)\n"
            "  --log FILE.csv    servo outputs, one row per tick: t_ms,pulse_left_us,pulse_right_us\n"
            "  --fast            while something moves, run ticks back to back (faster than real time)\n"
            "  --exit-after-ms N exit after N ms of tick time\n"
            "  --power-cut-after N  die (exit 75) at storage byte write number N (0-based), as a power loss\n"
            "  --power-cut-garbage  ... leaving 0xFF in the byte being written\n"
            "  --late-ticks      report ticks that ran late to the core (its late-tick alarm); off by default,\n"
            "                    as a desktop OS may hold a process up at any time\n"
            "  --line-in FILE    the start input: high while FILE's first byte is '1'\n"
            "  --line-log FILE.csv  the ready and fault outputs: t_ms,ready,fault at every change\n"
            "  SIGUSR1           an external reset (the reset pin, DTR): the core starts again, storage kept\n");
}

static void open_storage(const char *path)
{
    ssize_t n;
    H.storage_fd = open(path, O_RDWR | O_CREAT, 0644);
    if (H.storage_fd < 0) {
        fprintf(stderr, "palmorient-host: %s: %s\n", path, strerror(errno));
        exit(2);
    }
    memset(H.storage, 0xFF, sizeof H.storage);
    n = pread(H.storage_fd, H.storage, sizeof H.storage, 0);
    if (n < (ssize_t)sizeof H.storage) {
        /* new or short file: pad with erased bytes */
        if (n < 0)
            n = 0;
        if (pwrite(H.storage_fd, H.storage + n, sizeof H.storage - (size_t)n, n) != (ssize_t)(sizeof H.storage - (size_t)n)) {
            fprintf(stderr, "palmorient-host: %s: cannot write\n", path);
            exit(2);
        }
    }
}

static int open_pty(const char *link_path)
{
    int m = posix_openpt(O_RDWR | O_NOCTTY);
    int s;
    struct termios t;
    const char *name;
    if (m < 0 || grantpt(m) || unlockpt(m) || !(name = ptsname(m))) {
        perror("palmorient-host: pseudo-terminal");
        exit(2);
    }
    /* keep the slave open ourselves: the master then never sees EOF or EIO
     * when a client closes, and raw mode sticks */
    s = open(name, O_RDWR | O_NOCTTY);
    if (s < 0 || tcgetattr(s, &t)) {
        perror("palmorient-host: pseudo-terminal slave");
        exit(2);
    }
    cfmakeraw(&t);
    cfsetispeed(&t, B115200);
    cfsetospeed(&t, B115200);
    tcsetattr(s, TCSANOW, &t);
    /* packet mode: a read of the master says when a terminal flushed its
     * input, as pyserial does when it opens the port (the banner written
     * before that is gone: read_serial sends it again) */
    {
        int on = 1;
        H.packet = ioctl(m, TIOCPKT, &on) == 0;
    }
    if (link_path) {
        unlink(link_path);
        if (symlink(name, link_path)) {
            fprintf(stderr, "palmorient-host: symlink %s: %s\n", link_path, strerror(errno));
            exit(2);
        }
    }
    printf("pty: %s\n", name);
    fflush(stdout);
    return m;
}

static uint64_t now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u;
}

static void log_row(void)
{
    if (!H.log)
        return;
    fprintf(H.log, "%llu.%03llu,%u.%u,%u.%u\n", (unsigned long long)(H.sim_us / 1000u),
            (unsigned long long)(H.sim_us % 1000u), H.pwm[0] / 2u, (H.pwm[0] & 1u) * 5u, H.pwm[1] / 2u,
            (H.pwm[1] & 1u) * 5u);
}

/* Read what the core's receive ring can take (flow control, as a USB board
 * would); returns -1 at end of input (stdio mode). */
static int read_serial(void)
{
    uint8_t buf[FW_RX_SIZE + 1];
    uint8_t room = fw_rx_room(&g_fw);
    ssize_t n, i, first = 0;
    if (room == 0)
        return 0;
    n = read(H.ser_in, buf, (size_t)room + (H.packet ? 1u : 0u));
    if (n == 0)
        return -1;
    if (n < 0)
        return (errno == EAGAIN || errno == EINTR || errno == EIO) ? 0 : -1;
    if (H.packet) {
        if (buf[0] != TIOCPKT_DATA) {
            if (buf[0] & TIOCPKT_FLUSHREAD)
                fw_banner(&g_fw); /* a terminal opened the port (or flushed): what it missed */
            return 0;
        }
        first = 1;
    }
    for (i = first; i < n; i++)
        fw_rx_byte(&g_fw, buf[i]);
    return (int)(n - first);
}

int main(int argc, char **argv)
{
    const char *storage = "palmorient-storage.bin", *log_path = NULL, *link_path = NULL;
    int use_pty = 1, i;
    uint64_t next_tick, rows_unflushed = 0;
    int eof = 0;

    H.power_cut_after = -1;
    H.exit_after_ms = -1;
    H.watchdog_s = 2;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--pty"))
            use_pty = 1;
        else if (!strcmp(a, "--stdio"))
            use_pty = 0;
        else if (!strcmp(a, "--fast"))
            H.fast = 1;
        else if (!strcmp(a, "--power-cut-garbage"))
            H.power_cut_garbage = 1;
        else if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            return 0;
        } else if (v && !strcmp(a, "--storage")) {
            storage = v;
            i++;
        } else if (v && !strcmp(a, "--log")) {
            log_path = v;
            i++;
        } else if (v && !strcmp(a, "--link")) {
            link_path = v;
            i++;
        } else if (v && !strcmp(a, "--exit-after-ms")) {
            H.exit_after_ms = atoll(v);
            i++;
        } else if (v && !strcmp(a, "--power-cut-after")) {
            H.power_cut_after = atol(v);
            i++;
        } else if (!strcmp(a, "--late-ticks")) {
            H.late_ticks = 1;
        } else if (v && !strcmp(a, "--line-in")) {
            H.line_in = v;
            i++;
        } else if (v && !strcmp(a, "--line-log")) {
            H.line_log = fopen(v, "w");
            if (!H.line_log) {
                fprintf(stderr, "palmorient-host: %s: %s\n", v, strerror(errno));
                return 2;
            }
            fprintf(H.line_log, "t_ms,ready,fault\n");
            i++;
        } else {
            fprintf(stderr, "palmorient-host: unknown or incomplete option %s\n", a);
            usage(stderr);
            return 2;
        }
    }
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    signal(SIGALRM, on_watchdog);
    signal(SIGUSR1, on_reset);
    signal(SIGPIPE, SIG_IGN);
    open_storage(storage);
    if (log_path) {
        H.log = fopen(log_path, "w");
        if (!H.log) {
            fprintf(stderr, "palmorient-host: %s: %s\n", log_path, strerror(errno));
            return 2;
        }
        fprintf(H.log, "t_ms,pulse_left_us,pulse_right_us\n");
    }
    if (use_pty) {
        H.ser_in = H.ser_out = open_pty(link_path);
    } else {
        H.ser_in = 0;
        H.ser_out = 1;
    }
    fcntl(H.ser_in, F_SETFL, fcntl(H.ser_in, F_GETFL) | O_NONBLOCK);

    hal_watchdog_kick();
    H.reset_cause = FW_RESET_POWER_ON;
    fw_init(&g_fw);
    next_tick = now_us();
    while (!g_quit) {
        uint64_t period = 1000000u / (H.tick_hz ? H.tick_hz : 50u);
        uint64_t t = now_us();
        int busy = fw_busy(&g_fw);
        if (g_reset) {
            /* the reset pin: the outputs drop (no pulses) and the core starts again */
            g_reset = 0;
            H.reset_cause = FW_RESET_EXTERNAL;
            H.pwm[0] = H.pwm[1] = 0;
            fw_init(&g_fw);
            busy = 0;
        }
        if (H.fast && busy) {
            next_tick = t; /* no waiting while something moves */
        } else if (t < next_tick) {
            struct pollfd p = {H.ser_in, POLLIN, 0};
            int wait_ms = (int)((next_tick - t + 999u) / 1000u);
            if (eof || fw_rx_room(&g_fw) == 0)
                p.fd = -1;
            if (H.log && rows_unflushed) {
                fflush(H.log);
                rows_unflushed = 0;
            }
            poll(&p, 1, wait_ms);
        }
        if (!eof && read_serial() < 0) {
            eof = 1; /* stdio: input ended; keep running until the motion ends */
        }
        fw_poll(&g_fw);
        H.moving = fw_busy(&g_fw) != 0;
        t = now_us();
        if (t >= next_tick || (H.fast && fw_busy(&g_fw))) {
            if (H.late_ticks && !H.fast) {
                uint64_t due = t >= next_tick ? (t - next_tick) / period + 1u : 1u;
                if (due > 1u && !H.in_backlog)
                    fw_tick_late(&g_fw, (uint8_t)(due > 255u ? 255u : due));
                H.in_backlog = due > 1u;
            }
            H.sim_us += period;
            fw_tick(&g_fw);
            log_row();
            rows_unflushed++;
            fw_poll(&g_fw);
            H.moving = fw_busy(&g_fw) != 0;
            next_tick += period;
            if (next_tick + 10 * period < t && !H.late_ticks)
                next_tick = t; /* fell far behind (suspended): do not race to catch up */
            if (H.log && rows_unflushed >= 1000) {
                fflush(H.log);
                rows_unflushed = 0;
            }
        }
        if (H.exit_after_ms >= 0 && H.sim_us >= (uint64_t)H.exit_after_ms * 1000u)
            break;
        if (eof && !use_pty && !fw_busy(&g_fw))
            break;
    }
    if (H.log)
        fclose(H.log);
    if (H.line_log)
        fclose(H.line_log);
    return 0;
}
#endif
