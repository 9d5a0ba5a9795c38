//! One encoder channel while the world runs: where its disk is, which count it shows, and
//! the transitions generated but not yet handed to the device.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::analog::AnalogSource;
use super::encoder::{EncoderConfig, Mount, Thresholds};
use super::error::WorldError;
use super::gaussian::standard_normal;
use super::pending_queue::PendingQueue;
use super::speed_bound::MAX_EDGE_RATE_HZ;
use super::trajectory::{Crossings, Piece};

/// A generated transition waiting to be emitted.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Pending {
    pub(crate) time_s: f64,
    pub(crate) count: i64,
    pub(crate) x_true: f64,
}

#[derive(Clone, Debug)]
struct JitterSource {
    sigma: f64,
    rng: ChaCha8Rng,
}

/// The running state of one channel.
#[derive(Clone, Debug)]
pub(crate) struct Channel {
    thresholds: Thresholds,
    pub(crate) counts_per_rad: f64,
    pub(crate) offset: f64,
    pub(crate) mount: Mount,
    /// Count at the current true position.
    count: i64,
    /// True position at the current time, counts.
    pub(crate) x: f64,
    /// Count after the last emitted transition.
    pub(crate) emitted_count: i64,
    pub(crate) pending: PendingQueue,
    last_queued: f64,
    jitter: Option<JitterSource>,
    /// The analog sin/cos output, when the encoder has one.
    pub(crate) analog: Option<AnalogSource>,
    /// Pieces of motion faster than [`MAX_EDGE_RATE_HZ`]: their transitions were lost, the
    /// count jumped.
    pub(crate) overspeed: u64,
}

impl Channel {
    /// A channel whose disk starts at shaft angle `theta0` rad.
    pub(crate) fn new(
        cfg: &EncoderConfig,
        key: &str,
        seed: u64,
        theta0: f64,
    ) -> Result<Self, WorldError> {
        let thresholds = Thresholds::new(cfg, key, seed)?;
        if !cfg.offset.is_finite() {
            return Err(WorldError::invalid(format!("{key}.offset"), "must be finite"));
        }
        let jitter = match cfg.jitter {
            Some(j) if !(j.sigma.is_finite() && j.sigma >= 0.0) => {
                return Err(WorldError::invalid(
                    format!("{key}.jitter.sigma"),
                    "must be a finite number >= 0 (seconds)",
                ))
            }
            Some(j) if j.sigma > 0.0 => Some(JitterSource {
                sigma: j.sigma,
                rng: ChaCha8Rng::seed_from_u64(j.seed.unwrap_or(seed ^ 0x6a09_e667_f3bc_c909)),
            }),
            _ => None,
        };
        let analog = match &cfg.analog {
            Some(a) => Some(AnalogSource::new(
                a,
                &format!("{key}.analog"),
                cfg.counts_per_rev(),
                cfg.eccentricity,
                seed,
            )?),
            None => None,
        };
        if !(cfg.ratio.is_finite() && cfg.ratio > 0.0) {
            return Err(WorldError::invalid(format!("{key}.ratio"), "must be a finite number > 0"));
        }
        let counts_per_rad = f64::from(cfg.counts_per_rev()) * cfg.ratio / std::f64::consts::TAU;
        let x = counts_per_rad * theta0 + cfg.offset;
        let count = thresholds.count_at(x);
        Ok(Self {
            thresholds,
            counts_per_rad,
            offset: cfg.offset,
            mount: cfg.mount,
            count,
            x,
            emitted_count: count,
            pending: PendingQueue::with_capacity(4096),
            last_queued: f64::NEG_INFINITY,
            jitter,
            analog,
            overspeed: 0,
        })
    }

    /// Largest jitter the channel can add or remove, s.
    pub(crate) fn jitter_reach(&self) -> f64 {
        self.jitter.as_ref().map_or(0.0, |j| 4.0 * j.sigma)
    }

    /// Position in counts of a shaft-end angle.
    #[inline]
    pub(crate) fn to_counts(&self, theta: f64) -> f64 {
        self.counts_per_rad * theta + self.offset
    }

    /// Queues every transition of `path` over `[ta, tb]`, on which it is monotone and ends
    /// at `xb` (it starts at the channel's current position). `floor` is the earliest time
    /// a queued transition may carry (the last time already emitted).
    #[inline]
    pub(crate) fn cross<P: Crossings>(&mut self, path: &P, ta: f64, tb: f64, xb: f64, floor: f64) {
        // Transitions lie about a count apart: more counts than the counter follows in this
        // time are lost, as on a real counter, and cost one jump instead of one solve each.
        if (xb - self.x).abs() > (tb - ta) * MAX_EDGE_RATE_HZ + 2.0 {
            self.jump(tb, xb, floor);
            self.x = xb;
            return;
        }
        // Each root is bracketed by the whole piece, so the solves do not depend on one
        // another (the processor overlaps them) and their order follows from monotonicity.
        // Most steps of a coarse channel cross nothing: check before preparing the piece.
        let up = xb >= self.x;
        let first = if up {
            self.thresholds.level(self.count + 1) <= xb
        } else {
            self.thresholds.level(self.count) > xb
        };
        if first {
            let piece = path.piece(ta, tb, self.x, xb);
            if up {
                self.cross_up(path, &piece, xb, floor);
            } else {
                self.cross_down(path, &piece, xb, floor);
            }
        }
        self.x = xb;
    }

    /// Overspeed: hands over one transition at `t` carrying the count at `xb`.
    #[cold]
    fn jump(&mut self, t: f64, xb: f64, floor: f64) {
        let count = self.thresholds.count_at(xb);
        if count == self.count {
            return;
        }
        self.count = count;
        self.overspeed += 1;
        let time_s = not_before(not_before(t, self.last_queued), floor);
        self.last_queued = time_s;
        self.pending.push(Pending { time_s, count, x_true: xb });
    }

    #[inline]
    fn cross_up<P: Crossings>(&mut self, path: &P, piece: &Piece, xb: f64, floor: f64) {
        loop {
            let level = self.thresholds.level(self.count + 1);
            if level > xb {
                break;
            }
            self.count += 1;
            let t = path.crossing(piece, level);
            self.queue(path, t, level, floor);
        }
    }

    #[inline]
    fn cross_down<P: Crossings>(&mut self, path: &P, piece: &Piece, xb: f64, floor: f64) {
        loop {
            let level = self.thresholds.level(self.count);
            if level <= xb {
                break;
            }
            self.count -= 1;
            let t = path.crossing(piece, level);
            self.queue(path, t, level, floor);
        }
    }

    #[inline]
    fn queue<P: Crossings>(&mut self, path: &P, t: f64, level: f64, floor: f64) {
        let (time_s, x_true) = match &mut self.jitter {
            None => (not_before(not_before(t, self.last_queued), floor), level),
            Some(j) => {
                let noise =
                    (j.sigma * standard_normal(&mut j.rng)).clamp(-4.0 * j.sigma, 4.0 * j.sigma);
                let tj = not_before(not_before(t + noise, self.last_queued), floor);
                // The true position at the jittered time, to first order.
                let v = path.velocity(t);
                (tj, level + v * (tj - t))
            }
        };
        self.last_queued = time_s;
        self.pending.push(Pending { time_s, count: self.count, x_true });
    }
}

/// `t`, or `earliest` when `t` is before it (plain compare: cheaper than `f64::max`).
#[inline(always)]
fn not_before(t: f64, earliest: f64) -> f64 {
    if t < earliest {
        earliest
    } else {
        t
    }
}
