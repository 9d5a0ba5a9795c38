//! A first-in first-out queue of generated transitions: a vector read from a moving head,
//! cheaper than a ring buffer when it is drained completely most of the time.

use super::channel::Pending;

/// Transitions waiting to be handed to the device, oldest first.
#[derive(Clone, Debug, Default)]
pub(crate) struct PendingQueue {
    items: Vec<Pending>,
    head: usize,
}

impl PendingQueue {
    /// An empty queue with room for `capacity` transitions before it grows.
    pub(crate) fn with_capacity(capacity: usize) -> Self {
        Self { items: Vec::with_capacity(capacity), head: 0 }
    }

    /// Appends a transition.
    #[inline]
    pub(crate) fn push(&mut self, p: Pending) {
        if self.head == 0 {
            self.items.push(p);
            return;
        }
        if self.head == self.items.len() {
            self.items.clear();
            self.head = 0;
        } else if self.head >= 4096 && self.head * 2 >= self.items.len() {
            // Left-overs (jitter holds some back): move them to the front now and then.
            self.items.drain(..self.head);
            self.head = 0;
        }
        self.items.push(p);
    }

    /// The oldest transition.
    #[inline]
    pub(crate) fn front(&self) -> Option<&Pending> {
        self.items.get(self.head)
    }

    /// Drops the oldest transition.
    #[inline]
    pub(crate) fn pop_front(&mut self) {
        if self.head < self.items.len() {
            self.head += 1;
        }
    }

    /// Number of queued transitions.
    #[inline]
    pub(crate) fn len(&self) -> usize {
        self.items.len() - self.head
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(count: i64) -> Pending {
        Pending { time_s: count as f64, count, x_true: 0.0 }
    }

    #[test]
    fn first_in_first_out_across_refills() {
        let mut q = PendingQueue::with_capacity(2);
        for c in 0..10_000 {
            q.push(p(c));
            if c % 3 == 0 {
                assert_eq!(q.front().map(|x| x.count), Some(c / 3));
                q.pop_front();
            }
        }
        let mut next = q.front().map(|x| x.count).unwrap();
        while let Some(x) = q.front().copied() {
            assert_eq!(x.count, next);
            next += 1;
            q.pop_front();
        }
        assert_eq!(next, 10_000);
        assert_eq!(q.len(), 0);
    }
}
