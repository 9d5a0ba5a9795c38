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

#[cfg(test)]
mod tests {
    use super::*;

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
