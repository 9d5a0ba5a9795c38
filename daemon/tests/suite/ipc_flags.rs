//! shm-schema copies the estimator's flag bits (it depends on no crate of ours); the daemon
//! depends on both, so it checks the copies here.

use estimator::Flags;

#[test]
fn estimator_bits_are_copied_exactly() {
    let pairs = [
        (Flags::NO_STAMPS, shm_schema::FLAG_NO_STAMPS),
        (Flags::CLAMPED, shm_schema::FLAG_CLAMPED),
        (Flags::VELOCITY_BOUNDED, shm_schema::FLAG_VELOCITY_BOUNDED),
        (Flags::REDUCED_ORDER, shm_schema::FLAG_REDUCED_ORDER),
        (Flags::LOST_TRANSITIONS, shm_schema::FLAG_LOST_TRANSITIONS),
        (Flags::DIRECTION_GUESSED, shm_schema::FLAG_DIRECTION_GUESSED),
        (Flags::NO_VELOCITY, shm_schema::FLAG_NO_VELOCITY),
        (Flags::CORRECTION_CLAMPED, shm_schema::FLAG_CORRECTION_CLAMPED),
    ];
    let mut all = Flags::NONE;
    for (estimator_flag, copy) in pairs {
        assert_eq!(estimator_flag.bits(), copy, "{estimator_flag:?}");
        all |= estimator_flag;
    }
    // Every estimator bit fits in the estimator half of the field.
    assert_eq!(all.bits() & !shm_schema::ESTIMATOR_FLAGS_MASK, 0);
    // And the daemon's bits never collide with them.
    for (bit, name) in shm_schema::FLAG_NAMES {
        if bit & shm_schema::DAEMON_FLAGS_MASK != 0 {
            assert_eq!(bit & all.bits(), 0, "{name}");
        }
    }
}
