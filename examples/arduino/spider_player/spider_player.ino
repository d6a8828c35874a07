/*
 * spider_player: walks the spider-kit robot (4 legs, 12 servos) on an
 * Arduino Uno, from the compact keyframe tables that
 * `spider-gait export --format keys-h` writes, and side-steps obstacles seen
 * by an HC-SR04 with the fixed-order policy of robots/controller-fixed.yaml
 * (spider_player.h says exactly what it does).
 *
 * WIRING
 *   PCA9685 16-channel PWM board (the servos' driver; the Uno's core has no
 *   Servo library here, and 12 servos need a driver anyway):
 *     VCC -> Uno 5V, GND -> Uno GND, SDA -> A4 (SDA), SCL -> A5 (SCL);
 *     address 0x40 (all address jumpers open);
 *     V+ (servo power) from a separate 5-6 V supply that can deliver the
 *     stall current of 12 servos (several A), its ground joined to the
 *     Uno's GND. Never power the servos from the Uno's 5V pin.
 *   Servos on the PCA9685 channels of the tables' channel map
 *   (spider_forward_keys_channels, the robot file's servo channels): with
 *   the shipped robot, channels 0..11 = L11 L12 L13 L21 L22 L23 L31 L32 L33
 *   L41 L42 L43 (joint j of leg i; Leg1 front right, Leg2 front left, Leg3
 *   back left, Leg4 back right; joint 1 coxa, 2 femur, 3 tibia).
 *   HC-SR04 ultrasonic sensor, looking ahead: VCC -> 5V, GND -> GND,
 *   Trig -> D7, Echo -> D8.
 *   Serial monitor at 115200 baud: start-up messages and gait changes.
 *
 * START-UP
 *   The first command is 1500 us on every servo (q = 0, the shipped robot's
 *   servo centres, the pose the legs are assembled in); the legs then move
 *   in 2 s (100 steps of 20 ms) to the pose before forward's frame 0 (the
 *   table's last frame), and the robot walks forward. Power it up standing
 *   on a stand or on its belly.
 *
 * BUILD
 *   scripts/arduino.sh DIR OUT exports nothing itself: give it the folder
 *   of `spider-gait export --format keys-h,keys-bin --out DIR`. It copies
 *   the sketch and DIR's headers (the transitions too, without their
 *   folder) into a build folder and builds with arduino-builder for
 *   arduino:avr:uno. In the Arduino IDE: copy the 16 headers that
 *   spider_tables.c includes, and spider_keys.h, into this folder.
 *
 * SIMULATION BUILD (-DSPIDER_SIM, scripts/arduino.sh step c)
 *   The same player and the same I2C writes, but the frames are not
 *   timed, the sensor is a script (sim_distance_cm), and every pulse sent
 *   is also printed on the UART at 1 Mbaud, one line per frame:
 *     S <step> <v0> ... <v11>            a start-up step (us)
 *     F <table_id> <frame> <v0> ... <v11> a table frame (us; table_id is
 *                                         the table's GAIT_ID)
 *     T <max_step_us> <max_i2c_us> <reserve_us>
 *                                         the longest player step and I2C
 *                                         write of the run (timer-measured),
 *                                         and STEP_RESERVE_US
 *     M <static_bytes> <never_used_bytes> the SRAM taken by static data, and
 *                                         the bytes above it that the
 *                                         stack never reached
 *     END                                the run is over
 *   Lines starting with '#' are comments (gait changes); "ERROR ..." says
 *   why the firmware stopped.
 */
#include <Arduino.h>
#include <Wire.h>
#ifdef SPIDER_SIM
#include <avr/interrupt.h>
#include <avr/sleep.h>
#endif

#include "spider_player.h"

/* ---- pins ---- */
static const uint8_t SONAR_TRIG_PIN = 7;
static const uint8_t SONAR_ECHO_PIN = 8;

/* ---- PCA9685 ---- */
static const uint8_t PCA9685_ADDRESS = 0x40;
static const uint8_t PCA9685_MODE1 = 0x00;
static const uint8_t PCA9685_MODE2 = 0x01;
static const uint8_t PCA9685_LED0_ON_L = 0x06;
static const uint8_t PCA9685_PRE_SCALE = 0xFE;
static const uint8_t MODE1_RESTART = 0x80;
static const uint8_t MODE1_AI = 0x20; /* register auto-increment */
static const uint8_t MODE1_SLEEP = 0x10;
static const uint8_t MODE2_OUTDRV = 0x04; /* totem-pole outputs: drive the servo inputs directly */
static const uint8_t PCA9685_CHANNELS = 16;
/* The Wire buffer holds 32 bytes: the register address and 7 channels. */
static const uint8_t PCA9685_CHANNELS_PER_WRITE = 7;

/* The servo frame: 50 Hz, 20000 us. */
static const uint32_t SERVO_FRAME_US = 20000UL;
static const uint32_t PCA9685_OSC_HZ = 25000000UL; /* internal oscillator */
static const uint32_t SERVO_HZ = 1000000UL / SERVO_FRAME_US;
/* PRE_SCALE = round(osc / (4096 * rate)) - 1 = 121 for 50 Hz. */
static const uint8_t PCA9685_PRESCALE = (uint8_t)((PCA9685_OSC_HZ + 2048UL * SERVO_HZ) / (4096UL * SERVO_HZ) - 1);

/* ---- the sensor ---- */
/* pulseIn's timeout: an echo longer than 30 ms (about 5 m, beyond the
 * HC-SR04's 4 m) is no echo. */
static const unsigned long SONAR_TIMEOUT_US = 30000UL;
/* The HC-SR04 datasheet's shortest measurement cycle: a ping waits until
 * the previous one's echoes have died out. */
static const unsigned long SONAR_INTERVAL_US = 60000UL;
/* The sensor is read between two frames, in the time left before the next
 * frame's computation (so a frame is never late): pulseIn's timeout is cut
 * to that window. A window shorter than this cannot see 30 cm (the echo
 * starts about 0.5 ms after the trigger and lasts 58 us per cm): no ping
 * then. Beyond 30 cm the path counts as clear anyway. */
static const unsigned long SONAR_MIN_WINDOW_US = 3000UL;
/* Time kept free before each frame for spider_player_step() (the decoder
 * and the policy); the simulation build measures the real figure (T line). */
static const unsigned long STEP_RESERVE_US = 8000UL;

/* ---- start-up ---- */
static const int32_t START_US = 1500;  /* first command: the servo centres */
static const uint8_t START_STEPS = 100; /* to the start pose in 100 frames (2 s) */

#ifdef SPIDER_SIM
static const unsigned long SERIAL_BAUD = 1000000UL; /* exact at 16 MHz (UBRR 1 with U2X) */
/* The run stops after this many gait cycles (see sim_distance_cm). */
static const uint16_t SIM_CYCLES = 11;
#else
static const unsigned long SERIAL_BAUD = 115200UL;
#endif

static spider_player player;
static int16_t distance_cm = SPIDER_NO_ECHO; /* the latest reading */
static unsigned long next_frame_us;           /* when the next frame is due */
static unsigned long last_ping_us;
#ifdef SPIDER_SIM
static uint16_t sim_cycles_sent;  /* gait tables' last frames sent */
static uint32_t sim_frames_sent;  /* table frames sent */
static spider_frame sim_last;     /* the last one */

/*
 * Stack depth: before main() runs, every byte between the end of the static
 * data (_end) and the top of the stack is painted; at the end of the run,
 * the bytes still painted were never used by the stack (interrupts
 * included). Assembly: this runs before the C runtime is set up.
 */
extern uint8_t _end;
extern uint8_t __stack;
extern "C" void spider_paint_stack(void) __attribute__((naked, used, section(".init1")));
void spider_paint_stack(void)
{
    __asm volatile("    ldi r30, lo8(_end)\n"
                   "    ldi r31, hi8(_end)\n"
                   "    ldi r24, 0xc5\n"
                   "    ldi r25, hi8(__stack)\n"
                   "    rjmp 2f\n"
                   "1:  st Z+, r24\n"
                   "2:  cpi r30, lo8(__stack)\n"
                   "    cpc r31, r25\n"
                   "    brlo 1b\n"
                   "    breq 1b\n");
}

/* Bytes above the static data that the stack never reached. */
static uint16_t stack_never_used(void)
{
    const uint8_t *p = &_end;
    while (p <= &__stack && *p == 0xc5)
        ++p;
    return (uint16_t)(p - &_end);
}

static unsigned long max_step_us; /* longest spider_player_step() */
static unsigned long max_i2c_us;  /* longest frame write over I2C */
#endif

/*
 * The PCA9685 count (of 4096 per 20000 us frame) for a pulse of `us`
 * microseconds: round(us * 4096 / 20000), halves up, at most 4095.
 *
 * The PCA9685's 12-bit resolution at 50 Hz is 20000 / 4096 = 4.88 us per
 * count, so the tables' 1 us pulse steps are rounded by the driver to the
 * nearest 4.88 us (1500 us -> 307 counts = 1499.0 us; the servos' own dead
 * band is a few us). PRE_SCALE 121 makes the frame 4096 * 122 / 25 MHz =
 * 19988 us, 0.06 % short of 20000 us; the internal oscillator's own
 * tolerance is larger: measure the frame with a scope and adjust
 * PCA9685_OSC_HZ if the servos' centres look off.
 */
static uint16_t pulse_ticks(int32_t us)
{
    if (us <= 0)
        return 0;
    uint32_t t = ((uint32_t)us * 4096UL + SERVO_FRAME_US / 2) / SERVO_FRAME_US;
    return t > 4095 ? 4095 : (uint16_t)t;
}

static bool pca9685_write_reg(uint8_t reg, uint8_t value)
{
    Wire.beginTransmission(PCA9685_ADDRESS);
    Wire.write(reg);
    Wire.write(value);
    return Wire.endTransmission() == 0;
}

/* 50 Hz, auto-increment, totem-pole outputs; every output stays off until
 * the first frame. */
static bool pca9685_begin(void)
{
    bool ok = pca9685_write_reg(PCA9685_MODE1, MODE1_SLEEP); /* PRE_SCALE is writable only asleep */
    ok = pca9685_write_reg(PCA9685_PRE_SCALE, PCA9685_PRESCALE) && ok;
    ok = pca9685_write_reg(PCA9685_MODE2, MODE2_OUTDRV) && ok;
    ok = pca9685_write_reg(PCA9685_MODE1, MODE1_AI) && ok; /* wake up */
    delayMicroseconds(600);                                /* the oscillator starts within 500 us */
    ok = pca9685_write_reg(PCA9685_MODE1, MODE1_AI | MODE1_RESTART) && ok;
    return ok;
}

/* Sends the 12 pulses (us, L11..L43) to their channels. Channels that
 * follow each other go in one I2C write each (LEDn_ON = 0, LEDn_OFF =
 * the pulse's count). */
static bool pca9685_write_frame(const int32_t us[SPIDER_JOINTS])
{
    bool ok = true;
    uint8_t j = 0;
    while (j < SPIDER_JOINTS) {
        uint8_t ch = spider_table_channel(j);
        uint8_t n = 1;
        while (j + n < SPIDER_JOINTS && n < PCA9685_CHANNELS_PER_WRITE && spider_table_channel(j + n) == ch + n)
            ++n;
        Wire.beginTransmission(PCA9685_ADDRESS);
        Wire.write((uint8_t)(PCA9685_LED0_ON_L + 4 * ch));
        for (uint8_t k = 0; k < n; ++k) {
            uint16_t t = pulse_ticks(us[j + k]);
            Wire.write((uint8_t)0);          /* ON_L */
            Wire.write((uint8_t)0);          /* ON_H */
            Wire.write((uint8_t)(t & 0xFF)); /* OFF_L */
            Wire.write((uint8_t)(t >> 8));   /* OFF_H */
        }
        ok = Wire.endTransmission() == 0 && ok;
        j += n;
    }
    return ok;
}

/* ---- HC-SR04 ---- */

#ifndef SPIDER_SIM
/* One ping: distance in whole cm (echo_us / 58), or SPIDER_NO_ECHO when no
 * echo came back within timeout_us (nothing in range: no obstacle). */
static int16_t sonar_read_cm(unsigned long timeout_us)
{
    digitalWrite(SONAR_TRIG_PIN, LOW);
    delayMicroseconds(2);
    digitalWrite(SONAR_TRIG_PIN, HIGH);
    delayMicroseconds(10);
    digitalWrite(SONAR_TRIG_PIN, LOW);
    unsigned long echo_us = pulseIn(SONAR_ECHO_PIN, HIGH, timeout_us);
    if (echo_us == 0)
        return SPIDER_NO_ECHO;
    return (int16_t)(echo_us / 58);
}
#else
/*
 * The simulated sensor. The reading for a frame depends on the gait cycles
 * completed before it (transitions do not count) and on the frame sent
 * last: an obstacle at 20 cm while frames 100..199 of the 3rd and of the
 * 7th gait cycle are sent, nothing in range otherwise. With the fixed
 * order this plays: forward x3 (the 3rd sees the obstacle), forward-to-left,
 * left x3 (clear: the first clear cycle and 2 more), left-to-forward,
 * forward (sees the obstacle again within the episode: its next step),
 * forward-to-right, right x3, right-to-forward, forward. 11 gait cycles,
 * four gait changes through four transitions. tests/arduino.rs replays
 * the same script through the reference controller.
 */
static const int16_t SIM_OBSTACLE_CM = 20;

static int16_t sim_distance_cm(uint16_t cycles, const spider_frame *last)
{
    if (last == NULL || SPIDER_IS_TRANSITION(last->table))
        return SPIDER_NO_ECHO;
    if ((cycles == 2 || cycles == 6) && last->frame >= 100 && last->frame < 200)
        return SIM_OBSTACLE_CM;
    return SPIDER_NO_ECHO;
}
#endif

/* ---- output ---- */

static void print_gait(uint8_t gait)
{
    switch (gait) {
    case SPIDER_GAIT_FORWARD:
        Serial.print(F("forward"));
        break;
    case SPIDER_GAIT_BACKWARD:
        Serial.print(F("backward"));
        break;
    case SPIDER_GAIT_LEFT:
        Serial.print(F("left"));
        break;
    case SPIDER_GAIT_RIGHT:
        Serial.print(F("right"));
        break;
    default:
        Serial.print(gait);
    }
}

static void log_change(const spider_change &c)
{
    if (c.stopped) {
        Serial.print(F("# stopped walking "));
        print_gait(c.from);
        Serial.println(F(": the path is still blocked and every avoidance step has been tried"));
        return;
    }
    if (c.from == c.to)
        return;
    Serial.print(F("# "));
    print_gait(c.from);
    Serial.print(F(" -> "));
    print_gait(c.to);
    Serial.print(F(" via "));
    print_gait(c.from);
    Serial.print(F("-to-"));
    print_gait(c.to);
    if (c.reason_cm >= 0) {
        Serial.print(F(": obstacle at "));
        Serial.print(c.reason_cm);
        Serial.println(F(" cm"));
    } else {
        Serial.println(F(": path clear"));
    }
}

#ifdef SPIDER_SIM
static void print_values(const int32_t v[SPIDER_JOINTS])
{
    for (uint8_t j = 0; j < SPIDER_JOINTS; ++j) {
        Serial.print(' ');
        Serial.print(v[j]);
    }
    Serial.println();
}

static void sim_end(void)
{
    Serial.println(F("END"));
    Serial.flush();
    /* stop the CPU: simavr ends a run that sleeps with interrupts off */
    set_sleep_mode(SLEEP_MODE_PWR_DOWN);
    cli();
    sleep_mode();
}
#endif

/* Stops on an error: the message on the serial port, the LED blinking. */
static void halt(const __FlashStringHelper *why, int code, uint16_t table)
{
    Serial.print(F("ERROR "));
    Serial.print(why);
    Serial.print(F(" (code "));
    Serial.print(code);
    Serial.print(F(", table id "));
    Serial.print(table);
    Serial.println(')');
#ifdef SPIDER_SIM
    sim_end();
#endif
    pinMode(LED_BUILTIN, OUTPUT);
    for (;;) {
        digitalWrite(LED_BUILTIN, HIGH);
        delay(200);
        digitalWrite(LED_BUILTIN, LOW);
        delay(800);
    }
}

/* Waits until `t` (micros() time) unless it is past. */
static void wait_until(unsigned long t)
{
#ifdef SPIDER_SIM
    (void)t; /* the simulation does not wait the frame period */
#else
    while ((long)(t - micros()) > 0) {
    }
#endif
}

static void send_frame(const int32_t v[SPIDER_JOINTS])
{
#ifdef SPIDER_SIM
    unsigned long t0 = micros();
#endif
    if (!pca9685_write_frame(v))
        halt(F("the PCA9685 does not answer at 0x40"), 0, 0);
#ifdef SPIDER_SIM
    unsigned long dt = micros() - t0;
    if (dt > max_i2c_us)
        max_i2c_us = dt;
#endif
}

void setup()
{
    Serial.begin(SERIAL_BAUD);
    Serial.println(F("# spider_player: spider-kit compact tables, fixed-order policy"));
    pinMode(SONAR_TRIG_PIN, OUTPUT);
    digitalWrite(SONAR_TRIG_PIN, LOW);
    pinMode(SONAR_ECHO_PIN, INPUT);

    Wire.begin();
    Wire.setClock(400000UL);          /* I2C fast mode: a frame in about 1.5 ms */
    Wire.setWireTimeout(5000, true);  /* a bus fault is an error, not a hang */
    if (!pca9685_begin())
        halt(F("the PCA9685 does not answer at 0x40"), 0, 0);

    uint16_t bad = 0;
    int r = spider_player_init(&player, &bad);
    if (r != 0)
        halt(F("a built-in table is unusable"), r, bad);
    for (uint8_t j = 0; j < SPIDER_JOINTS; ++j) {
        if (spider_table_channel(j) >= PCA9685_CHANNELS)
            halt(F("a channel above 15 in the tables' channel map"), spider_table_channel(j), 0);
    }

    /* From the servo centres to the start pose, one step per frame. */
    int32_t target[SPIDER_JOINTS];
    r = spider_start_pose(target);
    if (r != 0)
        halt(F("cannot read forward's start pose"), r, SPIDER_GAIT_FORWARD);
    unsigned long t = micros();
    for (uint8_t k = 0; k <= START_STEPS; ++k) {
        int32_t v[SPIDER_JOINTS];
        for (uint8_t j = 0; j < SPIDER_JOINTS; ++j)
            v[j] = START_US + (target[j] - START_US) * (int32_t)k / (int32_t)START_STEPS;
        wait_until(t);
        send_frame(v);
#ifdef SPIDER_SIM
        Serial.print(F("S "));
        Serial.print(k);
        print_values(v);
#endif
        t += SERVO_FRAME_US;
    }
    next_frame_us = t;
    last_ping_us = micros() - SONAR_INTERVAL_US;
    Serial.println(F("# walking forward"));
}

void loop()
{
    spider_frame fr;
#ifdef SPIDER_SIM
    distance_cm = sim_distance_cm(sim_cycles_sent, sim_frames_sent ? &sim_last : NULL);
    unsigned long t0 = micros();
#endif
    int r = spider_player_step(&player, distance_cm, &fr);
#ifdef SPIDER_SIM
    unsigned long dt = micros() - t0;
    if (dt > max_step_us)
        max_step_us = dt;
#endif
    log_change(player.change);
    if (r == 0) {
        /* Stopped (log_change said why): the PCA9685 keeps sending the
         * last pulses, the robot stands on all four feet. */
#ifdef SPIDER_SIM
        sim_end();
#endif
        return;
    }
    if (r < 0)
        halt(F("the player failed"), r, player.table);

    wait_until(next_frame_us);
    send_frame(fr.values);
    unsigned long now = micros();
    next_frame_us += fr.period_us;
    if ((long)(now - next_frame_us) > 0)
        next_frame_us = now; /* more than a period late: do not rush to catch up */
#ifdef SPIDER_SIM
    Serial.print(F("F "));
    Serial.print(fr.table);
    Serial.print(' ');
    Serial.print(fr.frame);
    print_values(fr.values);
    sim_last = fr;
    ++sim_frames_sent;
    if (!SPIDER_IS_TRANSITION(fr.table) && fr.frame + 1u == fr.frames) {
        if (++sim_cycles_sent >= SIM_CYCLES) {
            Serial.print(F("T "));
            Serial.print(max_step_us);
            Serial.print(' ');
            Serial.print(max_i2c_us);
            Serial.print(' ');
            Serial.println(STEP_RESERVE_US);
            Serial.print(F("M "));
            Serial.print((unsigned)(&_end - (uint8_t *)RAMSTART));
            Serial.print(' ');
            Serial.println(stack_never_used());
            sim_end();
        }
    }
#else
    /* The sensor, between this frame and the next one's computation. */
    long window = (long)(next_frame_us - micros()) - (long)STEP_RESERVE_US;
    if (micros() - last_ping_us >= SONAR_INTERVAL_US && window >= (long)SONAR_MIN_WINDOW_US) {
        last_ping_us = micros();
        unsigned long timeout = (unsigned long)window < SONAR_TIMEOUT_US ? (unsigned long)window : SONAR_TIMEOUT_US;
        distance_cm = sonar_read_cm(timeout);
    }
#endif
}
