/*
 * uart_dump: runs an AVR firmware (ELF) in simavr and prints what it says
 * on UART0, line by line, on stdout. For the simulation build of
 * examples/arduino/spider_player (scripts/arduino.sh).
 *
 * simavr's own `simavr` binary prints UART lines only through its logger
 * (coloured, control characters turned into '.', on stdout mixed with its
 * messages) and never stops a firmware that keeps running; this harness
 * prints the bytes as they are and stops at the firmware's last line.
 *
 * It also plays the servo driver: a PCA9685 at I2C address 0x40 on the
 * TWI bus (registers MODE1, MODE2, LEDn_ON/OFF, PRE_SCALE; auto-increment;
 * PRE_SCALE writable only while MODE1's SLEEP bit is set, as on the chip).
 * After each UART line that starts with "F " or "S " (a frame the firmware
 * says it has sent) it prints the driver's 16 outputs as they stand:
 *
 *     P on0 off0 on1 off1 ... on15 off15
 *
 * (LEDn_ON and LEDn_OFF, 13 bits each: bit 12 is the full-on/full-off
 * flag), so that the pulses written over I2C can be checked against the
 * ones the firmware reports. After the line "END" it prints
 *
 *     PCA9685 mode1=0xMM mode2=0xMM prescale=N writes=N nacks=N
 *
 * and exits 0. Exit 1: the cycle budget ran out, or the firmware crashed
 * or stopped, before "END". Exit 2: bad arguments or an unreadable ELF.
 *
 * Usage: uart_dump [-m MCU] [-f HZ] [-c MAX_CYCLES] FIRMWARE.elf
 *   defaults: atmega328p, 16000000 Hz, 16e6 * 600 cycles (600 simulated s)
 *
 * Build: cc -O2 -Wall -Wextra -I/usr/include/simavr uart_dump.c -lsimavr
 * (Debian: libsimavr-dev).
 */
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "avr_twi.h"
#include "avr_uart.h"
#include "sim_avr.h"
#include "sim_elf.h"

#define PCA9685_ADDRESS 0x40
#define MODE1 0x00
#define MODE2 0x01
#define LED0_ON_L 0x06
#define LAST_LED_REG 0x45 /* LED15_OFF_H */
#define PRE_SCALE 0xFE
#define MODE1_SLEEP 0x10
#define MODE1_AI 0x20

typedef struct {
    avr_irq_t *irq;      /* our two IRQs: [TWI_IRQ_INPUT] to the AVR, [TWI_IRQ_OUTPUT] from it */
    int selected;        /* addressed in the current transaction */
    int index;           /* bytes written in the current transaction */
    uint8_t ptr;         /* register pointer */
    uint8_t reg[256];
    unsigned long writes, nacks;
} pca9685;

static pca9685 pca;
static char line[512];
static size_t line_len;
static int end_seen;

static void pca9685_reset(pca9685 *p)
{
    memset(p->reg, 0, sizeof p->reg);
    p->reg[MODE1] = 0x11; /* SLEEP | ALLCALL, the power-on value */
    p->reg[MODE2] = 0x04; /* OUTDRV */
    p->reg[PRE_SCALE] = 0x1E;
    /* LEDn_OFF_H bit 4 (full off) is set at power-on */
    for (int ch = 0; ch < 16; ++ch)
        p->reg[LED0_ON_L + 4 * ch + 3] = 0x10;
}

static void pca9685_write(pca9685 *p, uint8_t v)
{
    uint8_t r = p->ptr;
    if (r == PRE_SCALE && !(p->reg[MODE1] & MODE1_SLEEP)) {
        fprintf(stderr, "uart_dump: PCA9685: PRE_SCALE written while awake (ignored, as on the chip)\n");
    } else {
        p->reg[r] = v;
    }
    p->writes++;
    if (p->reg[MODE1] & MODE1_AI) {
        /* auto-increment rolls over from the last LED register to MODE1 */
        p->ptr = (r == LAST_LED_REG) ? 0 : (uint8_t)(r + 1);
    }
}

/* Messages from the AVR's TWI master (see simavr's i2c_eeprom part). */
static void pca9685_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    pca9685 *p = (pca9685 *)param;
    avr_twi_msg_irq_t v;
    v.u.v = value;

    if (v.u.twi.msg & TWI_COND_STOP) {
        p->selected = 0;
        p->index = 0;
    }
    if (v.u.twi.msg & TWI_COND_START) {
        p->selected = 0;
        p->index = 0;
        if ((v.u.twi.addr >> 1) == PCA9685_ADDRESS) {
            p->selected = v.u.twi.addr;
            avr_raise_irq(p->irq + TWI_IRQ_INPUT, avr_twi_irq_msg(TWI_COND_ACK, p->selected, 1));
        } else {
            p->nacks++;
        }
    }
    if (!p->selected)
        return;
    if (v.u.twi.msg & TWI_COND_WRITE) {
        avr_raise_irq(p->irq + TWI_IRQ_INPUT, avr_twi_irq_msg(TWI_COND_ACK, p->selected, 1));
        if (p->index == 0)
            p->ptr = v.u.twi.data; /* the first byte selects the register */
        else
            pca9685_write(p, v.u.twi.data);
        p->index++;
    }
    if (v.u.twi.msg & TWI_COND_READ) {
        uint8_t data = p->reg[p->ptr];
        if (p->reg[MODE1] & MODE1_AI)
            p->ptr = (p->ptr == LAST_LED_REG) ? 0 : (uint8_t)(p->ptr + 1);
        avr_raise_irq(p->irq + TWI_IRQ_INPUT, avr_twi_irq_msg(TWI_COND_READ, p->selected, data));
    }
}

static void print_outputs(const pca9685 *p)
{
    fputs("P", stdout);
    for (int ch = 0; ch < 16; ++ch) {
        const uint8_t *r = &p->reg[LED0_ON_L + 4 * ch];
        unsigned on = (unsigned)r[0] | ((unsigned)(r[1] & 0x1F) << 8);
        unsigned off = (unsigned)r[2] | ((unsigned)(r[3] & 0x1F) << 8);
        printf(" %u %u", on, off);
    }
    fputc('\n', stdout);
}

/* One byte written to UART0's data register. */
static void uart_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    char c = (char)value;
    if (c == '\r')
        return;
    if (c != '\n') {
        if (line_len < sizeof line - 1)
            line[line_len++] = c;
        return;
    }
    line[line_len] = 0;
    puts(line);
    if ((line[0] == 'F' || line[0] == 'S') && line[1] == ' ')
        print_outputs(&pca);
    if (strcmp(line, "END") == 0) {
        end_seen = 1;
        printf("PCA9685 mode1=0x%02x mode2=0x%02x prescale=%u writes=%lu nacks=%lu\n", pca.reg[MODE1],
               pca.reg[MODE2], pca.reg[PRE_SCALE], pca.writes, pca.nacks);
    }
    line_len = 0;
}

/* simavr's messages go to stderr, never between the UART lines. */
static void logger(struct avr_t *avr, const int level, const char *format, va_list ap)
{
    if (!avr || level <= avr->log)
        vfprintf(stderr, format, ap);
}

/* Sleep without waiting in real time (simavr's default sleeps for real). */
static void sleep_fast(avr_t *avr, avr_cycle_count_t how_long)
{
    (void)avr;
    (void)how_long;
}

int main(int argc, char **argv)
{
    const char *mcu = "atmega328p";
    unsigned long freq = 16000000UL;
    unsigned long long max_cycles = 16000000ULL * 600;
    const char *elf = NULL;
    for (int i = 1; i < argc; ++i) {
        if (!strcmp(argv[i], "-m") && i + 1 < argc)
            mcu = argv[++i];
        else if (!strcmp(argv[i], "-f") && i + 1 < argc)
            freq = strtoul(argv[++i], NULL, 10);
        else if (!strcmp(argv[i], "-c") && i + 1 < argc)
            max_cycles = strtoull(argv[++i], NULL, 10);
        else if (argv[i][0] != '-' && !elf)
            elf = argv[i];
        else {
            fprintf(stderr, "usage: uart_dump [-m MCU] [-f HZ] [-c MAX_CYCLES] FIRMWARE.elf\n");
            return 2;
        }
    }
    if (!elf) {
        fprintf(stderr, "usage: uart_dump [-m MCU] [-f HZ] [-c MAX_CYCLES] FIRMWARE.elf\n");
        return 2;
    }
    avr_global_logger_set(logger);

    elf_firmware_t fw;
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(elf, &fw) != 0) {
        fprintf(stderr, "uart_dump: cannot read %s\n", elf);
        return 2;
    }
    if (!fw.mmcu[0])
        snprintf(fw.mmcu, sizeof fw.mmcu, "%s", mcu);
    if (!fw.frequency)
        fw.frequency = (uint32_t)freq;
    avr_t *avr = avr_make_mcu_by_name(fw.mmcu);
    if (!avr) {
        fprintf(stderr, "uart_dump: simavr has no MCU '%s'\n", fw.mmcu);
        return 2;
    }
    avr_init(avr);
    avr->log = LOG_ERROR;
    avr_load_firmware(avr, &fw);
    avr->sleep = sleep_fast;

    /* UART0: no console echo of our own, every byte to uart_hook */
    uint32_t flags = 0;
    avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
    flags &= ~(uint32_t)AVR_UART_FLAG_STDIO;
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), uart_hook, NULL);

    /* the PCA9685 on the TWI bus */
    static const char *irq_names[2] = {[TWI_IRQ_INPUT] = "8>pca9685.out", [TWI_IRQ_OUTPUT] = "32<pca9685.in"};
    pca9685_reset(&pca);
    pca.irq = avr_alloc_irq(&avr->irq_pool, 0, 2, irq_names);
    avr_irq_register_notify(pca.irq + TWI_IRQ_OUTPUT, pca9685_hook, &pca);
    avr_connect_irq(pca.irq + TWI_IRQ_INPUT, avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_INPUT));
    avr_connect_irq(avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_OUTPUT), pca.irq + TWI_IRQ_OUTPUT);

    int state = cpu_Running;
    while (!end_seen && (state == cpu_Running || state == cpu_Sleeping) && avr->cycle < max_cycles)
        state = avr_run(avr);
    fflush(stdout);
    if (end_seen)
        return 0;
    if (avr->cycle >= max_cycles)
        fprintf(stderr, "uart_dump: no END after %llu cycles (%.1f simulated s)\n",
                (unsigned long long)avr->cycle, (double)avr->cycle / fw.frequency);
    else
        fprintf(stderr, "uart_dump: the firmware %s after %llu cycles, before END\n",
                state == cpu_Crashed ? "crashed" : "stopped", (unsigned long long)avr->cycle);
    return 1;
}
