/*
 * spider_player.c: table sequencing and the fixed-order avoidance policy
 * (see spider_player.h). A port of the reference controller's state
 * machine (src/runtime/controller.rs with Policy::fixed_order(), the
 * policy of robots/controller-fixed.yaml) for one sensor looking ahead.
 */
#include "spider_player.h"

/* One avoidance step: robots/controller-fixed.yaml, avoid[]. */
typedef struct avoid_step {
    uint8_t gait;
    uint8_t cycles;      /* most cycles walked in the step */
    uint8_t until_clear; /* the step ends once the path is clear */
} avoid_step;

static const avoid_step AVOID[SPIDER_AVOID_STEPS] = {
    {SPIDER_GAIT_LEFT, 5, 1},     /* 405 mm to the left */
    {SPIDER_GAIT_RIGHT, 8, 1},    /* back past the start and as far again */
    {SPIDER_GAIT_BACKWARD, 3, 0}, /* back away, 243 mm */
};

/* The gaits the policy walks: forward, then the avoidance gaits. */
static const uint8_t GAITS[4] = {SPIDER_GAIT_FORWARD, SPIDER_GAIT_LEFT, SPIDER_GAIT_RIGHT, SPIDER_GAIT_BACKWARD};

/* Starts the decoder on table `id`, before its frame 0. */
static int start_table(spider_player *p, uint16_t id)
{
    spider_table_info info;
    if (spider_table_lookup(id, &info) != 0)
        return SPIDER_ERR_NO_TABLE;
    if (spider_keys_start(&p->keys, info.keys, info.bytes) < 0)
        return SPIDER_ERR_MALFORMED;
    if (spider_keys_frame_count(&p->keys) != info.frames || info.frames == 0)
        return SPIDER_ERR_FRAME_COUNT;
    p->table = id;
    p->frames = info.frames;
    p->period_us = info.period_us;
    p->frame = -1;
    return 0;
}

int spider_player_init(spider_player *p, uint16_t *bad_table)
{
    unsigned a, b;
    int r;
    /* every gait of the policy and every transition between two of them */
    for (a = 0; a < 4; ++a) {
        for (b = 0; b < 4; ++b) {
            uint16_t id = a == b ? GAITS[a] : SPIDER_TRANSITION_ID(GAITS[a], GAITS[b]);
            r = start_table(p, id);
            if (r != 0) {
                if (bad_table)
                    *bad_table = id;
                return r;
            }
        }
    }
    r = spider_tables_check();
    if (r != 0) {
        if (bad_table)
            *bad_table = 0;
        return r;
    }
    r = start_table(p, SPIDER_GAIT_FORWARD);
    if (r != 0)
        return r;
    p->gait = SPIDER_GAIT_FORWARD;
    p->mode = SPIDER_MODE_FORWARD;
    p->step = 0;
    p->step_cycles = 0;
    p->clear_streak = 0;
    p->episode_open = 0;
    p->episode_step = 0;
    p->episode_clear = 0;
    p->clear_now = 1;
    p->blocked_cm = SPIDER_NO_ECHO;
    p->gait_cycles = 0;
    p->change.from = p->change.to = 0;
    p->change.reason_cm = SPIDER_NO_ECHO;
    p->change.stopped = 0;
    return 0;
}

/* Notes a reading: is the path clear now, and the first obstacle reading
 * since the last decision (latched: it counts at the next cycle end even
 * if the obstacle has gone by then). */
static void observe(spider_player *p, int16_t cm)
{
    p->clear_now = cm < 0 || cm > SPIDER_CLEAR_CM;
    if (cm >= 0 && cm <= SPIDER_OBSTACLE_CM && p->blocked_cm < 0)
        p->blocked_cm = cm;
}

/* Starts avoidance step k of the episode; the gait to walk, 0: stop
 * (every step has been tried). */
static uint8_t start_step(spider_player *p, uint8_t k)
{
    if (k >= SPIDER_AVOID_STEPS) {
        p->mode = SPIDER_MODE_STOPPED;
        return 0;
    }
    p->episode_open = 1;
    p->episode_step = (uint8_t)(k + 1); /* an obstacle met soon goes on with the next step */
    p->episode_clear = 0;
    p->mode = SPIDER_MODE_AVOIDING;
    p->step = k;
    p->step_cycles = 0;
    p->clear_streak = 0;
    return AVOID[k].gait;
}

/* The decision at the end of a cycle of p->gait: the gait of the next
 * cycle (p->gait to walk on), or 0 to stop. */
static uint8_t decide(spider_player *p, int16_t *reason_cm)
{
    int16_t blocked = p->blocked_cm;
    uint8_t clear = p->clear_now && blocked < 0;
    p->blocked_cm = SPIDER_NO_ECHO;
    *reason_cm = blocked;
    if (p->mode == SPIDER_MODE_FORWARD) {
        if (blocked >= 0)
            return start_step(p, p->episode_open ? p->episode_step : 0);
        if (p->episode_open && ++p->episode_clear >= SPIDER_EPISODE_CYCLES)
            p->episode_open = 0; /* the episode is over: the next obstacle starts at the first step */
        return p->gait;
    }
    if (p->mode == SPIDER_MODE_AVOIDING) {
        const avoid_step *s = &AVOID[p->step];
        uint8_t done, blocked_out;
        if (p->step_cycles < 255)
            p->step_cycles++;
        p->clear_streak = clear ? (uint8_t)(p->clear_streak + (p->clear_streak < 255)) : 0;
        if (s->until_clear) {
            /* the first clear cycle and SPIDER_AFTER_CLEAR_CYCLES more */
            done = p->clear_streak > SPIDER_AFTER_CLEAR_CYCLES;
            blocked_out = p->clear_streak == 0 && p->step_cycles >= s->cycles;
        } else {
            done = p->step_cycles >= s->cycles && p->clear_now;
            blocked_out = p->step_cycles >= s->cycles && !p->clear_now;
        }
        if (done) {
            p->mode = SPIDER_MODE_FORWARD;
            return SPIDER_GAIT_FORWARD;
        }
        if (blocked_out)
            return start_step(p, (uint8_t)(p->step + 1));
        return p->gait;
    }
    return 0;
}

int spider_player_step(spider_player *p, int16_t distance_cm, spider_frame *out)
{
    int32_t expected;
    int32_t f;
    int r;
    p->change.from = p->change.to = 0;
    p->change.reason_cm = SPIDER_NO_ECHO;
    p->change.stopped = 0;
    if (p->mode == SPIDER_MODE_STOPPED)
        return 0;
    observe(p, distance_cm);
    if (p->frame >= 0 && p->frame + 1 >= (int32_t)p->frames) {
        /* the table's last frame has been played: all four feet are down */
        if (SPIDER_IS_TRANSITION(p->table)) {
            r = start_table(p, p->gait); /* the transition is over: the new gait from frame 0 */
            if (r != 0)
                return r;
        } else {
            int16_t reason;
            uint8_t next;
            if (p->gait_cycles < 65535u)
                p->gait_cycles++;
            next = decide(p, &reason);
            if (next == 0) {
                p->change.from = p->change.to = p->gait;
                p->change.reason_cm = reason;
                p->change.stopped = 1;
                return 0;
            }
            if (next != p->gait) {
                p->change.from = p->gait;
                p->change.to = next;
                p->change.reason_cm = reason;
                r = start_table(p, SPIDER_TRANSITION_ID(p->gait, next));
                if (r != 0)
                    return r;
                p->gait = next;
            }
            /* else the same gait again: the decoder goes on at frame 0 */
        }
    }
    expected = (p->frame < 0 || p->frame + 1 >= (int32_t)p->frames) ? 0 : p->frame + 1;
    f = spider_keys_next(&p->keys, out->values);
    if (f != expected)
        return SPIDER_ERR_SEQUENCE;
    p->frame = f;
    out->table = p->table;
    out->frame = (uint16_t)f;
    out->frames = p->frames;
    out->period_us = p->period_us;
    return 1;
}

int spider_start_pose(int32_t values[SPIDER_JOINTS])
{
    spider_table_info info;
    spider_keys_player k;
    uint16_t n, i;
    if (spider_table_lookup(SPIDER_GAIT_FORWARD, &info) != 0)
        return SPIDER_ERR_NO_TABLE;
    if (spider_keys_start(&k, info.keys, info.bytes) < 0)
        return SPIDER_ERR_MALFORMED;
    n = spider_keys_frame_count(&k);
    if (n == 0)
        return SPIDER_ERR_FRAME_COUNT;
    for (i = 0; i < n; ++i) {
        if (spider_keys_next(&k, values) != (int32_t)i)
            return SPIDER_ERR_SEQUENCE;
    }
    return 0;
}
