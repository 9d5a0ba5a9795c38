//! The tracking-error summary of a controller run, accumulated without allocating.

/// Running statistics of the tracking error.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Tracking {
    /// Samples.
    pub count: u64,
    sum: f64,
    sum_sq: f64,
    /// Largest |error|.
    pub max_abs: f64,
    /// The last error.
    pub last: f64,
}

impl Tracking {
    /// Adds one error.
    pub fn add(&mut self, e: f64) {
        self.count += 1;
        self.sum += e;
        self.sum_sq += e * e;
        self.max_abs = self.max_abs.max(e.abs());
        self.last = e;
    }

    /// Mean error (0 without samples).
    pub fn mean(&self) -> f64 {
        if self.count == 0 {
            0.0
        } else {
            self.sum / self.count as f64
        }
    }

    /// Root-mean-square error (0 without samples).
    pub fn rms(&self) -> f64 {
        if self.count == 0 {
            0.0
        } else {
            (self.sum_sq / self.count as f64).sqrt()
        }
    }

    /// As JSON.
    pub fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "count": self.count,
            "mean": self.mean(),
            "rms": self.rms(),
            "max_abs": self.max_abs,
            "last": self.last,
        })
    }
}

/// The overshoot of a step response, judged against the value the response settles at
/// (so it needs no scale: it works on the reference encoder's counts as on the estimate's).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Overshoot {
    /// The step's direction (+1, −1; 0 before the step).
    sign: f64,
    start: Option<f64>,
    peak: f64,
    settled_sum: f64,
    settled_count: u64,
}

impl Overshoot {
    /// Before the step: nothing; at the step (`after` turns true) its start; after it the
    /// peak; in the settle window the final value. `sign`: the step's direction.
    pub fn add(&mut self, sign: f64, after: bool, settling: bool, y: f64) {
        if !after || !y.is_finite() {
            return;
        }
        if self.start.is_none() {
            self.start = Some(y);
            self.sign = sign;
            self.peak = y;
        }
        if (y - self.peak) * self.sign > 0.0 {
            self.peak = y;
        }
        if settling {
            self.settled_sum += y;
            self.settled_count += 1;
        }
    }

    /// The overshoot, % of the step (`None` without a step and a settled value).
    pub fn percent(&self) -> Option<f64> {
        let start = self.start?;
        if self.settled_count == 0 || self.sign == 0.0 {
            return None;
        }
        let end = self.settled_sum / self.settled_count as f64;
        let step = (end - start) * self.sign;
        if step <= 0.0 {
            return None;
        }
        Some(((self.peak - end) * self.sign / step * 100.0).max(0.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overshoot_is_the_peak_past_the_settled_value() {
        let mut o = Overshoot::default();
        o.add(1.0, false, false, 5.0);
        for y in [0.0, 50.0, 112.0, 105.0] {
            o.add(1.0, true, false, y);
        }
        for _ in 0..10 {
            o.add(1.0, true, true, 100.0);
        }
        assert!((o.percent().unwrap() - 12.0).abs() < 1e-9);
        let mut down = Overshoot::default();
        for y in [0.0, -50.0, -103.0] {
            down.add(-1.0, true, false, y);
        }
        down.add(-1.0, true, true, -100.0);
        assert!((down.percent().unwrap() - 3.0).abs() < 1e-9);
        assert_eq!(Overshoot::default().percent(), None);
    }

    #[test]
    fn rms_mean_and_max() {
        let mut t = Tracking::default();
        for e in [3.0, -4.0] {
            t.add(e);
        }
        assert_eq!(t.count, 2);
        assert_eq!(t.mean(), -0.5);
        assert!((t.rms() - 12.5f64.sqrt()).abs() < 1e-12);
        assert_eq!(t.max_abs, 4.0);
        assert_eq!(t.last, -4.0);
    }
}
