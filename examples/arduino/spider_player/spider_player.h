/*
 * spider_player.h: the player core of the spider_player sketch, in plain
 * C99 with no Arduino call, so that it also builds for any other MCU
 * (scripts/arduino.sh compiles it for a Cortex-M4 with -Werror).
 *
 * It plays spider-kit's compact keyframe tables (spider-gait export
 * --format keys-h) through the decoder of spider_keys.h, by the rules of
 * docs/table-format.md and docs/controller.md:
 *
 *  - a gait table is one cycle, looped: a frame every frame period;
 *  - the gait changes only after a gait's LAST frame (all four feet down),
 *    by playing the transition table A-to-B once, all its frames, then B
 *    from frame 0; nothing is decided while a transition plays;
 *  - the policy is the fixed order of robots/controller-fixed.yaml (the
 *    reference controller's Policy::fixed_order(), src/runtime/controller.rs):
 *    walk forward; at the end of a forward cycle in which the sensor saw an
 *    obstacle at SPIDER_OBSTACLE_CM or closer, take the next avoidance step
 *    of the episode: left (at most 5 cycles), then right (at most 8), then
 *    backward (exactly 3); a left or right step ends once the path has
 *    been clear for one cycle and SPIDER_AFTER_CLEAR_CYCLES more, and the
 *    robot walks forward again; an obstacle met within
 *    SPIDER_EPISODE_CYCLES forward cycles of the last step goes on with the
 *    next step; when every step has been tried, the robot stops (it stands
 *    on all four feet in the last pose). Obstacle readings are latched
 *    until the next cycle end. No heading, no turning gaits.
 *
 * The player never allocates. Call spider_player_step() once per frame
 * period with the latest distance reading; it returns the frame to send.
 */
#ifndef SPIDER_PLAYER_H
#define SPIDER_PLAYER_H

#include <stdint.h>

#include "spider_keys.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Gait ids: the binary header's (docs/table-format.md); a transition
 * table from gait a to gait b has the id 256 * a + b. */
#define SPIDER_GAIT_FORWARD 1u
#define SPIDER_GAIT_BACKWARD 2u
#define SPIDER_GAIT_LEFT 3u
#define SPIDER_GAIT_RIGHT 4u
#define SPIDER_TRANSITION_ID(a, b) ((uint16_t)(256u * (a) + (b)))
/* A table id above 255 is a transition's. */
#define SPIDER_IS_TRANSITION(id) ((id) > 255u)

/* The policy of robots/controller-fixed.yaml. */
#define SPIDER_OBSTACLE_CM 30 /* obstacle.threshold_cm: blocked at or below */
#define SPIDER_CLEAR_CM 30    /* obstacle.clear_cm: clear above (or no echo) */
#define SPIDER_AFTER_CLEAR_CYCLES 2
#define SPIDER_EPISODE_CYCLES 3
#define SPIDER_AVOID_STEPS 3 /* left 5 until clear, right 8 until clear, backward 3 */

/* A distance reading with no echo (nothing in range: the path is clear). */
#define SPIDER_NO_ECHO (-1)

#define SPIDER_JOINTS 12

/* What the player is doing between decisions. */
enum spider_mode {
    SPIDER_MODE_FORWARD = 0,
    SPIDER_MODE_AVOIDING = 1,
    SPIDER_MODE_STOPPED = 2
};

/* Why spider_player_init() or spider_player_step() failed. */
enum spider_player_error {
    SPIDER_ERR_NO_TABLE = -1,     /* a table the policy needs is not built in */
    SPIDER_ERR_MALFORMED = -2,    /* spider_keys_start() rejected a table */
    SPIDER_ERR_FRAME_COUNT = -3,  /* a table's frame count differs from its header macro */
    SPIDER_ERR_CHANNELS = -4,     /* the tables' channel maps differ */
    SPIDER_ERR_SEQUENCE = -5      /* the decoder returned an unexpected frame index */
};

/* One frame to send. */
typedef struct spider_frame {
    uint16_t table;                /* id of the table it is from (its GAIT_ID macro) */
    uint16_t frame;                /* its index in that table, 0..frames-1 */
    uint16_t frames;               /* that table's frame count */
    uint32_t period_us;            /* send the next frame this long after this one */
    int32_t values[SPIDER_JOINTS]; /* pulse widths (us), L11 L12 L13 L21 ... L43 */
} spider_frame;

/* What the last decision changed, for a log line (0 when nothing). */
typedef struct spider_change {
    uint8_t from, to;   /* gaits; to == from when the robot stopped */
    int16_t reason_cm;  /* the obstacle reading that caused it, or SPIDER_NO_ECHO */
    uint8_t stopped;    /* the robot stopped */
} spider_change;

typedef struct spider_player {
    spider_keys_player keys; /* the table being played */
    uint16_t table;          /* its id */
    uint16_t frames;         /* its frame count */
    uint32_t period_us;      /* its frame period */
    int32_t frame;           /* the frame last played, -1 before the first */
    uint8_t gait;            /* the gait walked, or entered by the transition playing */

    /* the policy's state (src/runtime/controller.rs, Brain) */
    uint8_t mode;            /* enum spider_mode */
    uint8_t step;            /* avoidance step walked (0..SPIDER_AVOID_STEPS-1) */
    uint8_t step_cycles;     /* cycles of that step completed */
    uint8_t clear_streak;    /* cycle ends in a row with the path clear */
    uint8_t episode_open;    /* an episode is open (an obstacle was met lately) */
    uint8_t episode_step;    /* the step its next obstacle takes */
    uint8_t episode_clear;   /* forward cycles without an obstacle in the episode */
    uint8_t clear_now;       /* the latest reading says clear */
    int16_t blocked_cm;      /* first obstacle reading since the last decision, or SPIDER_NO_ECHO */
    uint16_t gait_cycles;    /* gait cycles completed (transitions not counted) */
    spider_change change;    /* what the decision of the last step changed */
} spider_player;

/* The tables built into the firmware (spider_tables.c). */
typedef struct spider_table_info {
    const uint8_t *keys; /* the keys blob, in flash on AVR (read by the decoder) */
    uint16_t bytes;      /* SPIDER_<NAME>_KEYS_BYTES, its length */
    uint16_t frames;     /* SPIDER_<NAME>_KEYS_FRAME_COUNT */
    uint32_t period_us;  /* SPIDER_<NAME>_KEYS_FRAME_PERIOD_US */
} spider_table_info;

/* Fills *info for the table with this id; 0, or SPIDER_ERR_NO_TABLE. */
int spider_table_lookup(uint16_t id, spider_table_info *info);
/* The PWM channel of each joint, L11 ... L43 (every built-in table has the
 * same map: spider_tables_check() says so). */
uint8_t spider_table_channel(uint8_t joint);
/* 0 when every built-in table has forward's channel map, else SPIDER_ERR_CHANNELS. */
int spider_tables_check(void);

/* Checks every table the policy needs (present, accepted by the decoder,
 * frame count as its header says, one channel map) and gets ready to play
 * frame 0 of forward. 0, or an enum spider_player_error; on an error,
 * *bad_table (if not NULL) is the id of the table at fault. */
int spider_player_init(spider_player *p, uint16_t *bad_table);

/* The frame to send now. distance_cm is the latest reading of the
 * ultrasonic sensor (whole cm, or SPIDER_NO_ECHO). Returns 1 with *out
 * filled, 0 once the robot has stopped (nothing more to send), or an enum
 * spider_player_error. After a call, p->change says whether the decision
 * taken before this frame changed the gait. */
int spider_player_step(spider_player *p, int16_t distance_cm, spider_frame *out);

/* The last frame of forward's cycle, the pose the robot stands in before
 * frame 0 (docs/table-format.md: "move the servos slowly to the last
 * frame's pose" before the first cycle). 0, or an enum spider_player_error. */
int spider_start_pose(int32_t values[SPIDER_JOINTS]);

#ifdef __cplusplus
}
#endif

#endif
