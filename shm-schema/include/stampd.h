/*
 * stampd.h: the data stampd shares over iceoryx2 shared memory, and the client C API.
 *
 * The structs mirror the Rust types of the `shm-schema` crate exactly (same field names,
 * order, sizes, alignments and offsets; shm-schema's tests compile this header and compare
 * every field against the Rust layout). Every `_reserved` field is padding made explicit and
 * is written as zero. Layout versions: EstimateSample v3 (analog fields, command
 * times), Stats v3 (command, time-register and recording counters), every other type v1 (the iceoryx2
 * type names are "stampd::EstimateSample::v3", "stampd::RawSnapshot::v1", ...).
 *
 * The functions at the end are implemented by client-lib (libstampd_client, built as a
 * static and a shared library); this header only declares them.
 *
 * Permissions: iceoryx2 resources are owner-only, so a controller must run as the same user
 * as the daemon.
 */
#ifndef STAMPD_H
#define STAMPD_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- constants ------------------------------------------------------------------------ */

#define STAMPD_DEFAULT_PREFIX "stampd/sim0"
#define STAMPD_EVENT_NEW_ESTIMATE 1

#define STAMPD_NO_CYCLE UINT64_MAX /* EstimateSample.command_cycle: no command applied */
#define STAMPD_NO_AGE UINT64_MAX   /* SampleQuality.age_ticks: no stamp */

#define STAMPD_STAMP_REGISTERS 5
#define STAMPD_RAW_CHANNELS 2
#define STAMPD_ADC_INPUTS 4
#define STAMPD_LATENCY_BUCKETS 64

/* stampd_stats_t.record_state: the daemon's own recording ([record]) */
#define STAMPD_RECORD_OFF 0
#define STAMPD_RECORD_ACTIVE 1
#define STAMPD_RECORD_STOPPED 2 /* stopped after an error; the figures are those at the stop */

#define STAMPD_TRIGGER_NORMAL 0
#define STAMPD_TRIGGER_SKIP 1
#define STAMPD_TRIGGER_DELAY 2

/* flags: bits 0..15 are the estimator's, bits 16..31 the daemon's */
#define STAMPD_ESTIMATOR_FLAGS_MASK 0x0000FFFFu
#define STAMPD_DAEMON_FLAGS_MASK 0xFFFF0000u
#define STAMPD_FLAG_NO_STAMPS (1u << 0)
#define STAMPD_FLAG_CLAMPED (1u << 1)
#define STAMPD_FLAG_VELOCITY_BOUNDED (1u << 2)
#define STAMPD_FLAG_REDUCED_ORDER (1u << 3)
#define STAMPD_FLAG_LOST_TRANSITIONS (1u << 4)
#define STAMPD_FLAG_DIRECTION_GUESSED (1u << 5)
#define STAMPD_FLAG_NO_VELOCITY (1u << 6)
#define STAMPD_FLAG_CORRECTION_CLAMPED (1u << 12)
#define STAMPD_FLAG_DEADLINE_MISSED (1u << 16)
#define STAMPD_FLAG_RT_NOT_OBTAINED (1u << 17)
#define STAMPD_FLAG_WATCHDOG_TRIPPED (1u << 18)
#define STAMPD_FLAG_DEVICE_ERROR (1u << 19)
#define STAMPD_FLAG_GLITCH (1u << 20)
#define STAMPD_FLAG_OUTPUT_CLAMPED (1u << 21)
#define STAMPD_FLAG_LOST_STAMPS (1u << 22)
#define STAMPD_FLAG_NO_CONTROLLER (1u << 23)
#define STAMPD_FLAG_DEVICE_RECONNECTED (1u << 24)
#define STAMPD_FLAG_PREDICTED (1u << 25)
#define STAMPD_FLAG_STOPPING (1u << 26)
#define STAMPD_FLAG_TIME_STUCK (1u << 27) /* freeze time did not advance: count published */
#define STAMPD_FLAG_NOT_FINITE (1u << 28) /* estimate not finite: count published */

/* EstimateSample.analog_flags */
#define STAMPD_ANALOG_SATURATED (1u << 0)            /* an ADC sample at the end of its range */
#define STAMPD_ANALOG_DEAD_CHANNEL (1u << 1)         /* a channel's code stands still */
#define STAMPD_ANALOG_ZERO_RADIUS (1u << 2)          /* signals at the centre: no angle */
#define STAMPD_ANALOG_DISAGREES_WITH_COUNT (1u << 3) /* analog and digital disagree */
#define STAMPD_ANALOG_UNCALIBRATED (1u << 4)         /* no table: the rough position */
#define STAMPD_ANALOG_INVALID (1u << 5)              /* unusable: the digital position */
#define STAMPD_ANALOG_BAD_RADIUS (1u << 6)           /* radius out of band: distorted */

/* Command.flags */
#define STAMPD_COMMAND_ENABLE (1u << 0)
#define STAMPD_COMMAND_ZERO (1u << 1)

/* ---- shared-memory types -------------------------------------------------------------- */

/* How far an estimate can be trusted. */
typedef struct stampd_sample_quality {
    double residual;      /* RMS fit residual at the stamps, counts */
    uint64_t age_ticks;   /* newest stamp to freeze, device ticks (STAMPD_NO_AGE: none) */
    uint8_t stamps_used;  /* stamps the estimate used */
    uint8_t order;        /* polynomial order used */
    uint8_t _reserved[6];
} stampd_sample_quality_t;

/* One servo cycle's estimate ("<prefix>/ctl-estimate" for the controller and the loggers,
 * "<prefix>/estimate", republished unchanged by the daemon's relay, for the others).
 * *_ticks: device ticks, unwrapped; *_ns: host CLOCK_MONOTONIC ns. */
typedef struct stampd_estimate_sample {
    uint64_t sequence;       /* from 0, without gaps: a gap means this client lost samples */
    uint64_t cycle;          /* servo cycle (deadline index) */
    uint64_t freeze_ticks;   /* freeze time, device ticks */
    uint64_t freeze_ns;      /* freeze time, host monotonic ns */
    uint64_t publish_ns;     /* publish time, host monotonic ns */
    double position;         /* counts */
    double velocity;         /* counts/s */
    double acceleration;     /* counts/s^2 */
    int64_t count;           /* channel 1 count at the freeze, unwrapped */
    int64_t reference_count; /* channel 2 count, valid when reference_valid == 1 */
    stampd_sample_quality_t quality;
    uint32_t flags;          /* STAMPD_FLAG_* */
    uint8_t reference_valid;
    uint8_t _reserved[3];
    int64_t wake_latency_ns; /* wake time - deadline */
    double command_volts;    /* volts on the DAC at this freeze */
    uint64_t command_cycle;  /* cycle that command answered (STAMPD_NO_CYCLE: none) */
    double analog_position;  /* analog sin/cos interpolation, counts, table-corrected */
    double analog_rough;     /* the same before the calibration table, counts */
    uint32_t analog_flags;   /* STAMPD_ANALOG_* */
    uint8_t analog_enabled;  /* 1 when the daemon runs the analog interpolator */
    uint8_t _reserved_analog[3];
    uint64_t command_ns;          /* host monotonic ns the DAC was written with command_volts */
    uint64_t command_deadline_ns; /* same-cycle mode: an answer before this (host monotonic
                                     ns) is applied in this cycle; 0: next-cycle mode */
} stampd_estimate_sample_t;

/* One (count, stamp) register pair as read. */
typedef struct stampd_raw_stamp_pair {
    uint32_t count;  /* 32-bit count register */
    uint32_t _reserved;
    uint64_t stamp;  /* 50-bit stamp register */
} stampd_raw_stamp_pair_t;

/* One channel's frozen registers. */
typedef struct stampd_raw_channel {
    int64_t count;        /* current count, unwrapped */
    uint32_t counter_raw; /* current counter register as read */
    uint16_t status;      /* time-stamp status word as read */
    uint16_t skip_delay;  /* skip / delay count register as read */
    stampd_raw_stamp_pair_t pairs[STAMPD_STAMP_REGISTERS]; /* pairs[0] the newest */
    uint8_t trigger_mode;    /* STAMPD_TRIGGER_* */
    uint8_t new_transitions; /* pairs not seen in the previous snapshot */
    uint8_t lost;            /* 1: more transitions than the registers keep */
    uint8_t enabled;         /* 1: channel configured and read */
    uint8_t _reserved[4];
} stampd_raw_channel_t;

/* Everything read at one freeze ("<prefix>/raw"). */
typedef struct stampd_raw_snapshot {
    uint64_t sequence;        /* from 0, without gaps */
    uint64_t cycle;
    uint64_t freeze_ticks;    /* unwrapped */
    uint64_t system_time_raw; /* 50-bit system-time register as read */
    uint64_t freeze_ns;       /* host monotonic ns */
    stampd_raw_channel_t channels[STAMPD_RAW_CHANNELS];
    double dac_volts;
    uint16_t adc_raw[STAMPD_ADC_INPUTS];
    uint32_t flags;
    uint32_t _reserved;
} stampd_raw_snapshot_t;

/* Statistics since start ("<prefix>/stats"). Latency bucket k >= 1 starts at
 * 64 ns * 2^((k-1)/4) * (4 + (k-1)%4); bucket 0 holds everything below 256 ns. */
typedef struct stampd_stats {
    uint64_t sequence;
    uint64_t cycles;
    uint64_t overruns;
    uint64_t device_errors;
    uint64_t reconnects;
    uint64_t watchdog_trips;
    uint64_t glitches;
    uint64_t lost_stamp_cycles;
    int64_t wake_latency_min_ns;
    int64_t wake_latency_max_ns;
    double wake_latency_mean_ns;
    uint64_t compute_max_ns;
    double compute_mean_ns;
    double rate_hz;
    uint64_t uptime_ns;
    uint32_t controllers;
    uint32_t estimate_subscribers;
    uint32_t raw_subscribers;
    uint8_t rt_obtained;
    uint8_t _reserved[3];
    uint64_t wake_latency_histogram[STAMPD_LATENCY_BUCKETS];
    uint64_t commands_late;       /* cycles whose command was late (not watchdog trips) */
    uint64_t commands_same_cycle; /* cycles whose command answered the same cycle */
    uint64_t watchdog_cycles;     /* cycles at 0 V with the watchdog tripped */
    uint64_t command_deadline_ns; /* same-cycle mode: the deadline, ns after the estimate's publication; 0: off */
    uint64_t time_stuck_cycles;   /* cycles whose freeze time did not advance */
    uint64_t time_stuck_episodes; /* stuck system-time episodes */
    uint64_t nonfinite_cycles;    /* cycles whose estimate was not finite */
    /* the daemon's recording ([record]), as its recorder wrote it */
    uint32_t record_state;        /* STAMPD_RECORD_* */
    uint32_t relay_lost;          /* estimates the relay's clients missed (saturates); was _reserved_record */
    uint64_t record_cycles;       /* rows written to cycles.csv */
    uint64_t record_lost_cycles;  /* cycles not in the recording (inside reported gaps) */
    uint64_t record_lost_transition_cycles; /* cycles whose channel 1 lost transitions */
    uint64_t record_refused_rows; /* rows that could not be written */
} stampd_stats_t;

/* A controller's command ("<prefix>/command"). */
typedef struct stampd_command {
    uint64_t sequence;       /* the controller's own count */
    uint64_t cycle_answered; /* cycle of the estimate this answers */
    double volts;
    uint32_t flags;          /* STAMPD_COMMAND_* */
    uint32_t _reserved;
} stampd_command_t;

/* The user's units ("<prefix>/units", published once, history 1): the daemon's [units].
 * value = offset + counts * per_count; velocities scale by per_count alone. Estimates,
 * commands and recordings stay in counts: convert with the inline functions below. */
#define STAMPD_UNITS_NAME_LEN 24
typedef struct stampd_units {
    double per_count; /* units per count (not zero; negative reverses the direction) */
    double offset;    /* the value, in units, at count 0 */
    char name[STAMPD_UNITS_NAME_LEN]; /* "mm", NUL-padded UTF-8 ("counts" by default) */
} stampd_units_t;

#ifdef __cplusplus
#define STAMPD_STATIC_ASSERT(cond, msg) static_assert(cond, msg)
#define STAMPD_ALIGNOF(type) alignof(type)
#else
#define STAMPD_STATIC_ASSERT(cond, msg) _Static_assert(cond, msg)
#define STAMPD_ALIGNOF(type) _Alignof(type)
#endif
#define STAMPD_CHECK_LAYOUT(type, size)                                        \
    STAMPD_STATIC_ASSERT(sizeof(type) == (size), #type " has the wrong size"); \
    STAMPD_STATIC_ASSERT(STAMPD_ALIGNOF(type) == 8, #type " has the wrong alignment")

STAMPD_CHECK_LAYOUT(stampd_sample_quality_t, 24);
STAMPD_CHECK_LAYOUT(stampd_estimate_sample_t, 176);
STAMPD_CHECK_LAYOUT(stampd_raw_stamp_pair_t, 16);
STAMPD_CHECK_LAYOUT(stampd_raw_channel_t, 104);
STAMPD_CHECK_LAYOUT(stampd_raw_snapshot_t, 272);
STAMPD_CHECK_LAYOUT(stampd_stats_t, 744);
STAMPD_CHECK_LAYOUT(stampd_command_t, 32);
STAMPD_CHECK_LAYOUT(stampd_units_t, 40);
STAMPD_STATIC_ASSERT(offsetof(stampd_estimate_sample_t, quality) == 80, "estimate quality offset");
STAMPD_STATIC_ASSERT(offsetof(stampd_estimate_sample_t, flags) == 104, "estimate flags offset");
STAMPD_STATIC_ASSERT(offsetof(stampd_estimate_sample_t, command_cycle) == 128, "estimate command_cycle offset");
STAMPD_STATIC_ASSERT(offsetof(stampd_raw_channel_t, pairs) == 16, "raw channel pairs offset");
STAMPD_STATIC_ASSERT(offsetof(stampd_raw_snapshot_t, channels) == 40, "raw snapshot channels offset");
STAMPD_STATIC_ASSERT(offsetof(stampd_raw_snapshot_t, dac_volts) == 248, "raw snapshot dac_volts offset");
STAMPD_STATIC_ASSERT(offsetof(stampd_stats_t, wake_latency_histogram) == 136, "stats histogram offset");
STAMPD_STATIC_ASSERT(offsetof(stampd_stats_t, record_state) == 704, "stats record_state offset");
STAMPD_STATIC_ASSERT(offsetof(stampd_command_t, flags) == 24, "command flags offset");

#undef STAMPD_CHECK_LAYOUT
#undef STAMPD_ALIGNOF
#undef STAMPD_STATIC_ASSERT

/* ---- client C API (implemented by client-lib) ----------------------------------------- */

/* Return codes of the functions below. */
typedef enum stampd_status {
    STAMPD_OK = 0,
    STAMPD_TIMEOUT = 1,           /* no new estimate within the timeout */
    STAMPD_NO_DATA = 2,           /* nothing received yet */
    STAMPD_LATE = 3,              /* stampd_answer: sent after the estimate's command deadline;
                                     the daemon applies it at the next cycle */
    STAMPD_NO_DAEMON = -1,        /* no daemon serves this prefix (or it is gone) */
    STAMPD_CONTROLLER_BUSY = -2,  /* another controller holds the command service */
    STAMPD_INVALID_ARGUMENT = -3, /* null pointer, bad prefix or root, bad mode, or a command
                                     from a client opened without `controller` */
    STAMPD_INCOMPATIBLE = -4,     /* the daemon's types are another layout version */
    STAMPD_IPC_ERROR = -5         /* iceoryx2 failed */
} stampd_status_t;

/* stampd_wait modes */
#define STAMPD_WAIT_EVENT 0 /* block on the daemon's estimate event */
#define STAMPD_WAIT_SPIN 1  /* busy-poll for the lowest latency */

/* An open connection to one daemon. Opaque; one per thread. */
typedef struct stampd_client stampd_client_t;

/* Connects to the daemon serving `prefix` (NULL: STAMPD_DEFAULT_PREFIX). `root` is the
 * iceoryx2 root path, NULL for the default. With `controller` != 0 it also takes the command
 * service; a second controller gets STAMPD_CONTROLLER_BUSY. On success *out is set. */
stampd_status_t stampd_open(const char *prefix, const char *root, int controller,
                            stampd_client_t **out);

/* Waits for the next estimate (newer than the last one returned), at most timeout_ns, and
 * copies it to *out. mode: STAMPD_WAIT_EVENT or STAMPD_WAIT_SPIN. Does not allocate. */
stampd_status_t stampd_wait(stampd_client_t *client, uint64_t timeout_ns, int mode,
                            stampd_estimate_sample_t *out);

/* Answers the estimate *estimate with `volts` (enabled; controllers only): wait, then
 * answer. STAMPD_OK when sent before the estimate's command_deadline_ns (same-cycle mode:
 * written to the DAC in the estimate's own cycle) or in the next-cycle mode; STAMPD_LATE
 * when sent after it (applied at the next cycle). */
stampd_status_t stampd_answer(stampd_client_t *client, const stampd_estimate_sample_t *estimate,
                              double volts);

/* Copies the newest estimate received so far to *out, without waiting. */
stampd_status_t stampd_latest(stampd_client_t *client, stampd_estimate_sample_t *out);

/* Sends a command answering the estimate of cycle `cycle_answered` (controllers only). */
stampd_status_t stampd_send_command(stampd_client_t *client, uint64_t cycle_answered, double volts,
                                    uint32_t flags);

/* Copies the newest statistics to *out. */
stampd_status_t stampd_stats(stampd_client_t *client, stampd_stats_t *out);

/* Closes the connection (a controller's last command should carry STAMPD_COMMAND_ZERO). */
void stampd_close(stampd_client_t *client);

/* Copies the daemon's units to *out. They arrive with the first estimate (call it after the
 * first stampd_wait); before it, plain counts (scale 1, offset 0, "counts"). */
stampd_status_t stampd_units(stampd_client_t *client, stampd_units_t *out);

/* Conversions between counts and the user's units. */
static inline double stampd_units_position(const stampd_units_t *u, double counts) {
    return u->offset + counts * u->per_count;
}
static inline double stampd_units_counts(const stampd_units_t *u, double value) {
    return (value - u->offset) / u->per_count;
}
static inline double stampd_units_rate(const stampd_units_t *u, double counts_per_s) {
    return counts_per_s * u->per_count;
}

/* A static, human-readable description of a status code. */
const char *stampd_status_str(stampd_status_t status);

#ifdef __cplusplus
}
#endif

#endif /* STAMPD_H */
