//! What the loop publishes and what a controller sends back: the `shm-schema` types,
//! re-exported, so the loop writes straight into the values that go into shared memory.

pub use shm_schema::{
    latency_bucket, Command, EstimateSample, RawChannel, RawSnapshot, RawStampPair, SampleQuality,
    Stats, COMMAND_ENABLE, COMMAND_ZERO, DAEMON_FLAGS_MASK, FLAG_DEADLINE_MISSED,
    FLAG_DEVICE_ERROR, FLAG_DEVICE_RECONNECTED, FLAG_GLITCH, FLAG_LOST_STAMPS, FLAG_NOT_FINITE,
    FLAG_NO_CONTROLLER, FLAG_OUTPUT_CLAMPED, FLAG_PREDICTED, FLAG_RT_NOT_OBTAINED, FLAG_STOPPING,
    FLAG_TIME_STUCK, FLAG_WATCHDOG_TRIPPED, LATENCY_BUCKETS, NO_AGE, NO_CYCLE, TRIGGER_DELAY,
    TRIGGER_NORMAL, TRIGGER_SKIP,
};

#[cfg(test)]
mod tests {
    use estimator::Flags;

    /// shm-schema copies the estimator's flag bits (it depends on no crate of ours): check
    /// the copies.
    #[test]
    fn estimator_flag_bits_match_shm_schema() {
        let pairs = [
            (Flags::NO_STAMPS, shm_schema::FLAG_NO_STAMPS),
            (Flags::CLAMPED, shm_schema::FLAG_CLAMPED),
            (Flags::VELOCITY_BOUNDED, shm_schema::FLAG_VELOCITY_BOUNDED),
            (Flags::REDUCED_ORDER, shm_schema::FLAG_REDUCED_ORDER),
            (Flags::LOST_TRANSITIONS, shm_schema::FLAG_LOST_TRANSITIONS),
            (Flags::DIRECTION_GUESSED, shm_schema::FLAG_DIRECTION_GUESSED),
            (Flags::NO_VELOCITY, shm_schema::FLAG_NO_VELOCITY),
            (
                Flags::CORRECTION_CLAMPED,
                shm_schema::FLAG_CORRECTION_CLAMPED,
            ),
        ];
        for (ours, theirs) in pairs {
            assert_eq!(ours.bits(), theirs, "{ours:?}");
        }
    }
}
