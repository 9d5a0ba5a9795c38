//! Which side of the play (backlash) the motor drives.

/// Which side of the play the motor drives, from a drive signal (the command, or without
/// one the velocity): the sign of the last drive beyond `±threshold`, held in between.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SideTracker {
    threshold: f64,
    side: f64,
}

impl SideTracker {
    /// A tracker that changes side when the drive passes `±threshold` (`threshold ≥ 0`).
    pub fn new(threshold: f64) -> Self {
        SideTracker { threshold: threshold.abs(), side: 0.0 }
    }

    /// Feeds one drive value; returns the side: +1, -1, or 0 before any drive was seen.
    pub fn update(&mut self, drive: f64) -> f64 {
        if drive > self.threshold {
            self.side = 1.0;
        } else if drive < -self.threshold {
            self.side = -1.0;
        }
        self.side
    }

    /// The current side.
    pub fn side(&self) -> f64 {
        self.side
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn side_tracker_holds_between_thresholds() {
        let mut s = SideTracker::new(0.1);
        assert_eq!(s.update(0.05), 0.0);
        assert_eq!(s.update(0.2), 1.0);
        assert_eq!(s.update(-0.05), 1.0);
        assert_eq!(s.update(-0.2), -1.0);
    }
}
