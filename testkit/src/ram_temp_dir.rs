//! A temporary directory in RAM, for tests that sync many files.

/// A fresh temporary directory on `/dev/shm` (tmpfs) where the machine has one, else in the
/// system's temporary directory. It goes when the returned [`tempfile::TempDir`] drops.
///
/// For tests that write and sync hundreds of files, such as the recording format's property
/// tests: a sync on tmpfs returns at once, on a disk it waits for the disk. Their 1024 CI
/// cases took 44 s of wall time for 6 s of CPU in the system's temporary directory, 12 s
/// here. What they test is the format; the writer's syncs are tested on disk elsewhere.
///
/// # Panics
/// When no temporary directory can be made at all.
#[allow(clippy::expect_used)]
pub fn ram_temp_dir() -> tempfile::TempDir {
    tempfile::tempdir_in("/dev/shm")
        .or_else(|_| tempfile::tempdir())
        .expect("a temporary directory")
}
