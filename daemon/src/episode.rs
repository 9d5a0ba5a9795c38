//! Conditions that last several cycles (a glitching counter, a stuck system-time register,
//! a non-finite estimate): reported once when they begin and once when they end, with
//! their length, never once per cycle.

/// What one cycle's observation changed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Edge {
    /// Nothing new.
    Same,
    /// The condition began in this cycle.
    Began,
    /// The condition ended in this cycle after `cycles` cycles.
    Ended {
        /// How long it lasted.
        cycles: u64,
    },
}

/// One condition's episodes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Episode {
    active_for: Option<u64>,
    /// Episodes begun.
    pub episodes: u64,
    /// Cycles with the condition.
    pub cycles: u64,
}

impl Episode {
    /// Books one cycle with (`active`) or without the condition.
    pub fn observe(&mut self, active: bool) -> Edge {
        match (self.active_for, active) {
            (None, true) => {
                self.active_for = Some(1);
                self.episodes += 1;
                self.cycles += 1;
                Edge::Began
            }
            (Some(n), true) => {
                self.active_for = Some(n + 1);
                self.cycles += 1;
                Edge::Same
            }
            (Some(n), false) => {
                self.active_for = None;
                Edge::Ended { cycles: n }
            }
            (None, false) => Edge::Same,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_episode_is_reported_at_its_edges_only() {
        let mut e = Episode::default();
        let seen: Vec<_> = [false, true, true, true, false, false, true, false]
            .iter()
            .map(|a| e.observe(*a))
            .collect();
        assert_eq!(
            seen,
            [
                Edge::Same,
                Edge::Began,
                Edge::Same,
                Edge::Same,
                Edge::Ended { cycles: 3 },
                Edge::Same,
                Edge::Began,
                Edge::Ended { cycles: 1 },
            ]
        );
        assert_eq!((e.episodes, e.cycles), (2, 4));
    }
}
