//! # microgiant: the facts of the TUeDACS/1 MicroGiant
//!
//! The data-acquisition device stampd reads: its register addresses, status bits, storage
//! modes, widths and the status codes of its vendor calls, in one place for the simulator
//! (`hw-sim`) and the daemon. The source is T.A.C. Verschuren's thesis, appendix C and
//! section 5.2.2; where the thesis is silent the value is the simulator's choice, and its
//! documentation says so (the DAC and ADC registers, the current counter, the mode values,
//! the status codes). A real device with other firmware is configured in the daemon's
//! `[device.registers]`, whose defaults are these.
//!
//! - [registers](crate#registers): addresses ([`FREEZE`], [`TS_STATUS`],
//!   [`stamp_count`], ...), status bits ([`STATUS_ENABLE`], ...), modes ([`StorageMode`] and its register values [`MODE_SKIP`], ...),
//!   widths ([`STAMP_SLOTS`], [`STAMP_BITS`], [`ADC_MAX`], [`ADC_MID`], ...), the clock
//!   ([`CLOCK_HZ`]) and the delay resolution ([`DELAY_RESOLUTION_S`]);
//! - [`td_status`]: what the vendor calls return.
//!
//! ## Registers
//!
//! Addresses are 16-bit *word* addresses, as in the vendor calls of the thesis (appendix C.1):
//! a 32-bit register occupies two consecutive addresses, low word first (`addr` holds bits
//! 15..0, `addr + 1` bits 31..16). A 32-bit read (`tdGetLong`) at a register's base address
//! gives the whole register (or a 16-bit register, zero-extended); a 16-bit read
//! (`tdGetWord`) gives a 16-bit register, or either half of a 32-bit one.
//!
//! | address (ch1 / ch2) | width | access | register | source |
//! |---|---|---|---|---|
//! | `0x51` / `0x52` | 16 | rw | quadrature trigger mode select: storage mode `0` normal, `1` skip, `2` delay | thesis (addresses); values: simulator choice |
//! | `0xB0` / `0xD0` | 16 | rw + ro | time-stamp status word (bits below) | thesis (addresses) |
//! | `0xB1` / `0xD1` | 16 | rw | skip / delay count | thesis (`0xB1`); `0xD1`: simulator choice, same layout |
//! | `0xB2 + 6k` / `0xD2 + 6k` | 32 | ro, frozen | stamp register `k+1` (k = 0..4): quadrature count | thesis |
//! | `0xB4 + 6k` / `0xD4 + 6k` | 32 | ro, frozen | stamp register `k+1`: time stamp bits 49..32 | thesis (ch1), same layout (ch2) |
//! | `0xB6 + 6k` / `0xD6 + 6k` | 32 | ro, frozen | stamp register `k+1`: time stamp bits 31..0 | thesis (ch1), same layout (ch2) |
//! | `0xA2` | 16 | wo | freeze: any write latches all frozen registers at once | thesis |
//! | `0xA4` | 32 | ro, frozen | system time at the freeze, bits 49..32 | thesis |
//! | `0xA6` | 32 | ro, frozen | system time at the freeze, bits 31..0 | thesis |
//! | `0x40` / `0x42` | 32 | ro, frozen | current quadrature counter (32-bit, wrapping) | simulator choice |
//! | `0x60` / `0x61` | 16 | rw | DAC output, two's complement, ±10 V full scale | simulator choice |
//! | `0x70` / `0x71` | 16 | ro, live | ADC input, 12-bit raw value in bits 11..0 | simulator choice |
//!
//! Stamp register 1 holds the newest stored transition, register 5 the oldest (thesis
//! section 5.2.2: on each stored transition register 1 moves to register 2, and so on).
//!
//! Time-stamp status word bits:
//! - bit 0 (rw): enable time stamping. The counter counts regardless; transitions are stored
//!   only while this bit is set.
//! - bits 7..1 (rw): stored and read back, no effect in the simulator (the seed writes `0x0004`
//!   here before enabling; the storage mode itself is the trigger mode select register).
//! - bit 8 (ro, frozen): at least one transition was stored between the previous freeze and
//!   this one.
//! - bit 9 (ro, frozen): more than five transitions were stored between the previous freeze
//!   and this one, so the stamp registers no longer hold all of them.
//! - bits 15..10: read as zero. Writes to bits 15..8 are ignored.
//!
//! Skip / delay count `s`: in skip mode, after a stored transition the next `s` transitions are
//! not stored and the `(s+1)`-th is; in delay mode, transitions are not stored for
//! `s × delay resolution` after a stored one (the simulator's `DeviceConfig` sets the
//! resolution). Writing the mode, the skip / delay count or the
//! enable bit restarts the pattern: the next transition is stored. The register is 16 bits, so
//! the thesis's skip value 65536 and delay value 65536 (6.7 s at the manual's 102.4 µs) are
//! out of reach: the largest is 65535.
//!
//! ## Example
//! ```
//! // Stamp register 3 of channel 1 (the third newest transition): count, then the stamp's
//! // high and low halves, 6 words per register from 0xB2 (thesis appendix C).
//! assert_eq!(microgiant::stamp_count(0, 2), 0xBE);
//! assert_eq!(microgiant::stamp_hi(0, 2), 0xC0);
//! assert_eq!(microgiant::stamp_lo(0, 2), 0xC2);
//! assert_eq!(microgiant::STAMP_SLOTS, 5);
//! assert_eq!(microgiant::STAMP_MASK, (1u64 << 50) - 1);
//! ```

#![no_std]

mod registers;
mod storage_mode;
pub mod td_status;

pub use registers::*;
pub use storage_mode::{StorageMode, UnknownStorageMode, STORAGE_MODES};
