/*
 * spider_tables.c: the compact tables built into the firmware, the four
 * gaits of the fixed-order policy and the 12 transitions between them.
 *
 * The headers are generated, not checked in: `spider-gait export --format
 * keys-h --out DIR` writes DIR/NAME.keys.h, DIR/transitions/A-to-B.keys.h
 * and DIR/spider_keys.h; copy all of them (the transitions too, without
 * their folder) next to this file. scripts/arduino.sh does that.
 *
 * Each header defines `static const` data; this is the one file that
 * includes them. On AVR the keys blobs sit in flash (SPIDER_TABLE_STORAGE
 * is PROGMEM) and the decoder reads them with pgm_read_byte.
 */
#include "spider_player.h"

#include "forward.keys.h"
#include "backward.keys.h"
#include "left.keys.h"
#include "right.keys.h"
#include "forward-to-backward.keys.h"
#include "forward-to-left.keys.h"
#include "forward-to-right.keys.h"
#include "backward-to-forward.keys.h"
#include "backward-to-left.keys.h"
#include "backward-to-right.keys.h"
#include "left-to-forward.keys.h"
#include "left-to-backward.keys.h"
#include "left-to-right.keys.h"
#include "right-to-forward.keys.h"
#include "right-to-backward.keys.h"
#include "right-to-left.keys.h"

/* X(MACRO_NAME, array_name, expected id) for every built-in table. */
#define SPIDER_TABLES(X)                                      \
    X(FORWARD, forward, 1)                                    \
    X(BACKWARD, backward, 2)                                  \
    X(LEFT, left, 3)                                          \
    X(RIGHT, right, 4)                                        \
    X(FORWARD_TO_BACKWARD, forward_to_backward, 256 * 1 + 2)  \
    X(FORWARD_TO_LEFT, forward_to_left, 256 * 1 + 3)          \
    X(FORWARD_TO_RIGHT, forward_to_right, 256 * 1 + 4)        \
    X(BACKWARD_TO_FORWARD, backward_to_forward, 256 * 2 + 1)  \
    X(BACKWARD_TO_LEFT, backward_to_left, 256 * 2 + 3)        \
    X(BACKWARD_TO_RIGHT, backward_to_right, 256 * 2 + 4)      \
    X(LEFT_TO_FORWARD, left_to_forward, 256 * 3 + 1)          \
    X(LEFT_TO_BACKWARD, left_to_backward, 256 * 3 + 2)        \
    X(LEFT_TO_RIGHT, left_to_right, 256 * 3 + 4)              \
    X(RIGHT_TO_FORWARD, right_to_forward, 256 * 4 + 1)        \
    X(RIGHT_TO_BACKWARD, right_to_backward, 256 * 4 + 2)      \
    X(RIGHT_TO_LEFT, right_to_left, 256 * 4 + 3)

/* The headers' gait ids are the ones the player asks for (checked by the
 * preprocessor: a table exported under another name does not build). */
#if SPIDER_FORWARD_KEYS_GAIT_ID != 1 || SPIDER_BACKWARD_KEYS_GAIT_ID != 2 || \
    SPIDER_LEFT_KEYS_GAIT_ID != 3 || SPIDER_RIGHT_KEYS_GAIT_ID != 4
#error "a gait table header has an unexpected SPIDER_..._KEYS_GAIT_ID"
#endif
#if SPIDER_FORWARD_TO_BACKWARD_KEYS_GAIT_ID != 258 || SPIDER_FORWARD_TO_LEFT_KEYS_GAIT_ID != 259 || \
    SPIDER_FORWARD_TO_RIGHT_KEYS_GAIT_ID != 260 || SPIDER_BACKWARD_TO_FORWARD_KEYS_GAIT_ID != 513 || \
    SPIDER_BACKWARD_TO_LEFT_KEYS_GAIT_ID != 515 || SPIDER_BACKWARD_TO_RIGHT_KEYS_GAIT_ID != 516 || \
    SPIDER_LEFT_TO_FORWARD_KEYS_GAIT_ID != 769 || SPIDER_LEFT_TO_BACKWARD_KEYS_GAIT_ID != 770 || \
    SPIDER_LEFT_TO_RIGHT_KEYS_GAIT_ID != 772 || SPIDER_RIGHT_TO_FORWARD_KEYS_GAIT_ID != 1025 || \
    SPIDER_RIGHT_TO_BACKWARD_KEYS_GAIT_ID != 1026 || SPIDER_RIGHT_TO_LEFT_KEYS_GAIT_ID != 1027
#error "a transition table header has an unexpected SPIDER_..._KEYS_GAIT_ID"
#endif

int spider_table_lookup(uint16_t id, spider_table_info *info)
{
    switch (id) {
#define SPIDER_LOOKUP(NAME, name, expected)                        \
    case expected:                                                 \
        info->keys = spider_##name##_keys;                         \
        info->bytes = (uint16_t)SPIDER_##NAME##_KEYS_BYTES;        \
        info->frames = (uint16_t)SPIDER_##NAME##_KEYS_FRAME_COUNT; \
        info->period_us = SPIDER_##NAME##_KEYS_FRAME_PERIOD_US;    \
        return 0;
        SPIDER_TABLES(SPIDER_LOOKUP)
#undef SPIDER_LOOKUP
    default:
        return SPIDER_ERR_NO_TABLE;
    }
}

uint8_t spider_table_channel(uint8_t joint)
{
    return joint < SPIDER_JOINTS ? spider_forward_keys_channels[joint] : 0xFF;
}

/* Compares a map with forward's element by element at constant indices:
 * the compiler folds it to a constant, so the other tables' maps take no
 * RAM on AVR (where `static const` data is copied to RAM). */
#define SPIDER_SAME_MAP(m)                                                                          \
    ((m)[0] == spider_forward_keys_channels[0] && (m)[1] == spider_forward_keys_channels[1] &&    \
     (m)[2] == spider_forward_keys_channels[2] && (m)[3] == spider_forward_keys_channels[3] &&    \
     (m)[4] == spider_forward_keys_channels[4] && (m)[5] == spider_forward_keys_channels[5] &&    \
     (m)[6] == spider_forward_keys_channels[6] && (m)[7] == spider_forward_keys_channels[7] &&    \
     (m)[8] == spider_forward_keys_channels[8] && (m)[9] == spider_forward_keys_channels[9] &&    \
     (m)[10] == spider_forward_keys_channels[10] && (m)[11] == spider_forward_keys_channels[11])

int spider_tables_check(void)
{
#define SPIDER_CHECK(NAME, name, expected)                    \
    if (!SPIDER_SAME_MAP(spider_##name##_keys_channels))      \
        return SPIDER_ERR_CHANNELS;
    SPIDER_TABLES(SPIDER_CHECK)
#undef SPIDER_CHECK
    return 0;
}
