/* spider_keys.h: the player of spider-kit's compact keyframe tables
 * (NAME.keys.h), written by spider-gait export with every such table.
 *
 * C99 with <stdint.h> only; no allocation, no floating point. It plays a
 * table's keys array frame by frame and computes exactly the values that
 * spider-kit's Rust player (spider_table::keys) and its checks compute: the
 * layout and the interpolation rule are in docs/table-format.md, section
 * "Compact keyframe tables".
 *
 *     spider_keys_player p;
 *     if (spider_keys_start(&p, spider_forward_keys, SPIDER_FORWARD_KEYS_BYTES) != 0) { ... }
 *     for (;;) {
 *         int32_t v[12];
 *         int32_t frame = spider_keys_next(&p, v);  // 0 .. N-1, then 0 again
 *         // send v[0..11] (L11 .. L43) to the servos, wait the frame period
 *     }
 *
 * On AVR the keys arrays are in flash (PROGMEM) and are read with
 * pgm_read_byte; define SPIDER_KEYS_READ_BYTE(address) before including this
 * file to read them some other way. The player trusts a table that
 * spider-gait wrote and checked (compile it into the firmware); it checks
 * the structure it reads (track bounds, gaps, shape codes) and reports a
 * malformed table, but a corrupted table should be caught by its CRC
 * (SPIDER_..._KEYS_CRC32, the CRC-32 of NAME.keys.bin) or by
 * `spider-gait inspect` before it is compiled in.
 */
#ifndef SPIDER_KEYS_H
#define SPIDER_KEYS_H

#include <stdint.h>

#ifndef SPIDER_TABLE_STORAGE
#if defined(__AVR__)
#include <avr/pgmspace.h>
#define SPIDER_TABLE_STORAGE PROGMEM
#else
#define SPIDER_TABLE_STORAGE
#endif
#endif

#ifndef SPIDER_KEYS_READ_BYTE
#if defined(__AVR__)
#include <avr/pgmspace.h>
#define SPIDER_KEYS_READ_BYTE(address) pgm_read_byte(address)
#else
#define SPIDER_KEYS_READ_BYTE(address) (*(const uint8_t *)(address))
#endif
#endif

/* Errors of spider_keys_start (and of a malformed span met while playing). */
#define SPIDER_KEYS_OK 0
#define SPIDER_KEYS_BAD_HEADER (-1)
#define SPIDER_KEYS_BAD_TRACK (-2)

/* One leg's place in its track. */
typedef struct {
    uint32_t bit;        /* bit position of the next span in the track's stream */
    uint16_t from_frame; /* frame of the current span's first keyframe */
    uint8_t gap;         /* frames of the current span; 0 at the last frame */
    uint8_t shape;       /* shape code 0..8 of the current span */
    int32_t from[3];     /* the leg's values at from_frame */
    int32_t delta[3];    /* their change over the span */
    int32_t bow[3];      /* the span's bow of each value */
} spider_keys_track;

typedef struct spider_keys_player {
    const uint8_t *keys;   /* the table's keys array */
    uint16_t frame_count;  /* N */
    uint16_t frame;        /* the frame spider_keys_next returns next */
    uint8_t units;         /* 1 PWM microseconds, 2 0.01 degree, 3 1e-4 rad */
    uint8_t order[7];      /* Exp-Golomb orders: gap, deltas 1-3, bows 1-3 */
    uint16_t start[4];     /* byte offset of each track's bit stream */
    uint16_t end[4];       /* byte offset where each track ends */
    uint16_t bytes;        /* length of the keys array */
    spider_keys_track leg[4];
} spider_keys_player;

static inline uint16_t spider_keys_u16_(const uint8_t *at)
{
    return (uint16_t)(SPIDER_KEYS_READ_BYTE(at) | ((uint16_t)SPIDER_KEYS_READ_BYTE(at + 1) << 8));
}

/* n / d rounded to the nearest integer, halves away from zero (d > 0). */
static inline int64_t spider_keys_div_round_(int64_t n, int64_t d)
{
    uint64_t a = n < 0 ? (uint64_t)0 - (uint64_t)n : (uint64_t)n;
    uint64_t q = (a + (uint64_t)d / 2u) / (uint64_t)d;
    return n < 0 ? -(int64_t)q : (int64_t)q;
}

/* The fraction of the way a span of shape `shape` has gone at step t of
 * `span`, times 65536, rounded (halves up). */
static inline uint32_t spider_keys_weight(uint8_t shape, uint8_t t, uint8_t span)
{
    uint64_t s = span, u = t, wn, wd;
    if (t >= span) {
        return 65536u;
    }
    switch (shape) {
    case 0: /* linear */
        wn = u;
        wd = s;
        break;
    case 1: /* accelerate */
        wn = u * u;
        wd = s * s;
        break;
    case 2: /* decelerate */
        wn = u * (2u * s - u);
        wd = s * s;
        break;
    case 3: /* smoothstep */
        wn = u * u * (3u * s - 2u * u);
        wd = s * s * s;
        break;
    default: { /* trapezoid, ramps of m/10 of the time, m = shape - 3 */
        uint64_t m = (uint64_t)(shape - 3u);
        if (m < 1u) {
            m = 1u;
        }
        if (m > 5u) {
            m = 5u;
        }
        wd = 2u * m * (10u - m) * s * s;
        if (10u * u < m * s) {
            wn = 100u * u * u;
        } else if (10u * u <= (10u - m) * s) {
            wn = (20u * u - m * s) * m * s;
        } else {
            wn = wd - 100u * (s - u) * (s - u);
        }
        break;
    }
    }
    return (uint32_t)((2u * wn * 65536u + wd) / (2u * wd));
}

/* The value at step t of `span` from `from` to `to` along `shape` with the
 * span's bow:
 *   w = spider_keys_weight(shape, t, span)
 *   v = from + round((to - from) * w / 65536) + round(bow * 4w(65536 - w) / 2^32)
 * each division rounding halves away from zero. */
static inline int32_t spider_interpolate_weighted_(uint32_t weight, int32_t from, int32_t to,
                                                   int32_t bow)
{
    int64_t w = (int64_t)weight;
    int64_t one = 65536;
    int64_t line = spider_keys_div_round_(((int64_t)to - (int64_t)from) * w, one);
    int64_t hump = 4 * w * (one - w);
    int64_t arc = spider_keys_div_round_((int64_t)bow * hump, one * one);
    return (int32_t)((int64_t)from + line + arc);
}

static inline int32_t spider_interpolate(uint8_t shape, int32_t from, int32_t to, int32_t bow,
                                         uint8_t t, uint8_t span)
{
    return spider_interpolate_weighted_(spider_keys_weight(shape, t, span), from, to, bow);
}

/* Reads `count` bits (at most 31) of leg `leg`'s stream, most significant
 * first; -1 past the end of the track. */
static inline int spider_keys_bits_(const spider_keys_player *p, uint8_t leg, uint32_t *bit,
                                    uint8_t count, uint32_t *out)
{
    uint32_t v = 0;
    uint8_t i;
    for (i = 0; i < count; ++i) {
        uint32_t at = (uint32_t)p->start[leg] + (*bit >> 3);
        uint8_t byte;
        if (at >= p->end[leg]) {
            return -1;
        }
        byte = SPIDER_KEYS_READ_BYTE(p->keys + at);
        v = (v << 1) | (uint32_t)((byte >> (7u - (*bit & 7u))) & 1u);
        ++*bit;
    }
    *out = v;
    return 0;
}

/* An Exp-Golomb code of order k: at most 32 bits after the leading 0s (their
   count plus k at most 31). */
static inline int spider_keys_eg_(const spider_keys_player *p, uint8_t leg, uint32_t *bit,
                                  uint8_t k, uint32_t *out)
{
    uint8_t zeros = 0;
    uint32_t b, rest;
    for (;;) {
        if (spider_keys_bits_(p, leg, bit, 1, &b) != 0) {
            return -1;
        }
        if (b == 1u) {
            break;
        }
        ++zeros;
        if (zeros + k > 31u) {
            return -1;
        }
    }
    if (spider_keys_bits_(p, leg, bit, (uint8_t)(zeros + k), &rest) != 0) {
        return -1;
    }
    *out = (((uint32_t)1 << (zeros + k)) | rest) - ((uint32_t)1 << k);
    return 0;
}

static inline int32_t spider_keys_unzigzag_(uint32_t z)
{
    return (z & 1u) ? -(int32_t)(z >> 1) - 1 : (int32_t)(z >> 1);
}

/* Reads leg `leg`'s span that starts at its from_frame. */
static inline int spider_keys_span_(spider_keys_player *p, uint8_t leg)
{
    spider_keys_track *t = &p->leg[leg];
    uint32_t bit = t->bit, gap, shape, f[6];
    uint8_t i;
    if (spider_keys_eg_(p, leg, &bit, p->order[0], &gap) != 0 ||
        spider_keys_bits_(p, leg, &bit, 4, &shape) != 0) {
        return SPIDER_KEYS_BAD_TRACK;
    }
    for (i = 0; i < 6; ++i) {
        if (spider_keys_eg_(p, leg, &bit, p->order[i + 1], &f[i]) != 0) {
            return SPIDER_KEYS_BAD_TRACK;
        }
    }
    if (gap >= 255u || shape > 8u || (uint32_t)t->from_frame + gap + 1u >= p->frame_count) {
        return SPIDER_KEYS_BAD_TRACK;
    }
    t->bit = bit;
    t->gap = (uint8_t)(gap + 1u);
    t->shape = (uint8_t)shape;
    for (i = 0; i < 3; ++i) {
        t->delta[i] = spider_keys_unzigzag_(f[i]);
        t->bow[i] = spider_keys_unzigzag_(f[i + 3]);
    }
    return SPIDER_KEYS_OK;
}

/* Starts the tracks at frame 0. */
static inline int spider_keys_rewind_(spider_keys_player *p)
{
    uint8_t leg, j;
    p->frame = 0;
    for (leg = 0; leg < 4; ++leg) {
        spider_keys_track *t = &p->leg[leg];
        const uint8_t *first = p->keys + p->start[leg] - 6u;
        t->bit = 0;
        t->from_frame = 0;
        t->gap = 0;
        t->shape = 0;
        for (j = 0; j < 3; ++j) {
            uint16_t raw = spider_keys_u16_(first + 2u * j);
            t->from[j] = p->units == 1u ? (int32_t)raw : (int32_t)(int16_t)raw;
            t->delta[j] = 0;
            t->bow[j] = 0;
        }
        if (p->frame_count > 1u && spider_keys_span_(p, leg) != SPIDER_KEYS_OK) {
            return SPIDER_KEYS_BAD_TRACK;
        }
    }
    return SPIDER_KEYS_OK;
}

/* Starts playing the keys array `keys` (of `bytes` bytes, the
 * SPIDER_..._KEYS_BYTES of its header) from frame 0. Returns
 * SPIDER_KEYS_OK, or a negative SPIDER_KEYS_BAD_... code. */
static inline int spider_keys_start(spider_keys_player *p, const uint8_t *keys, uint16_t bytes)
{
    uint8_t i;
    p->keys = keys;
    p->bytes = bytes;
    if (bytes < 18u) {
        return SPIDER_KEYS_BAD_HEADER;
    }
    p->frame_count = spider_keys_u16_(keys);
    p->units = SPIDER_KEYS_READ_BYTE(keys + 2);
    for (i = 0; i < 7; ++i) {
        p->order[i] = SPIDER_KEYS_READ_BYTE(keys + 3 + i);
        if (p->order[i] > 15u) {
            return SPIDER_KEYS_BAD_HEADER;
        }
    }
    for (i = 0; i < 4; ++i) {
        p->start[i] = (uint16_t)(spider_keys_u16_(keys + 10 + 2 * i) + 6u);
    }
    for (i = 0; i < 4; ++i) {
        p->end[i] = i < 3 ? (uint16_t)(p->start[i + 1] - 6u) : bytes;
        if (p->start[i] > p->end[i]) {
            return SPIDER_KEYS_BAD_HEADER;
        }
    }
    if (p->frame_count == 0u || p->units < 1u || p->units > 3u || p->start[0] != 24u) {
        return SPIDER_KEYS_BAD_HEADER;
    }
    return spider_keys_rewind_(p);
}

/* Frames of the table's cycle. */
static inline uint16_t spider_keys_frame_count(const spider_keys_player *p)
{
    return p->frame_count;
}

/* Writes the 12 values (L11 .. L43) of the next frame into `values` and
 * returns its index, 0 .. N-1; after the last frame the table starts again
 * at frame 0. Returns a negative SPIDER_KEYS_BAD_TRACK (values unchanged)
 * if a span cannot be read. */
static inline int32_t spider_keys_next(spider_keys_player *p, int32_t values[12])
{
    uint16_t f;
    uint8_t leg, j;
    if (p->frame >= p->frame_count && spider_keys_rewind_(p) != SPIDER_KEYS_OK) {
        return SPIDER_KEYS_BAD_TRACK;
    }
    f = p->frame;
    for (leg = 0; leg < 4; ++leg) {
        spider_keys_track *t = &p->leg[leg];
        uint8_t step;
        uint32_t w;
        if (t->gap != 0u && f == (uint16_t)(t->from_frame + t->gap)) {
            for (j = 0; j < 3; ++j) {
                t->from[j] += t->delta[j];
                t->delta[j] = 0;
                t->bow[j] = 0;
            }
            t->from_frame = f;
            t->gap = 0;
            t->shape = 0;
            if ((uint32_t)f + 1u < p->frame_count && spider_keys_span_(p, leg) != SPIDER_KEYS_OK) {
                return SPIDER_KEYS_BAD_TRACK;
            }
        }
        step = (uint8_t)(f - t->from_frame);
        /* One weight for the leg's three joints. */
        w = spider_keys_weight(t->shape, step, t->gap);
        for (j = 0; j < 3; ++j) {
            values[leg * 3u + j] =
                spider_interpolate_weighted_(w, t->from[j], t->from[j] + t->delta[j], t->bow[j]);
        }
    }
    p->frame = (uint16_t)(f + 1u);
    return (int32_t)f;
}

#endif /* SPIDER_KEYS_H */
