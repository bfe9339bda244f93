//! Handshake stimulus: random valid gaps and random ready backpressure, deterministic
//! from a seed. The driver obeys the valid/ready rule of docs/ARCHITECTURE.md section 3:
//! once it raises valid it holds the same transaction until a cycle in which ready was
//! high; while idle it drives random data with valid low, so a unit that looks at data
//! without valid is caught.

use crate::SplitMix64;

/// Traffic shape of a phase: percentage of cycles with a new transaction offered, and
/// percentage of cycles with the consumer ready.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Traffic {
    pub valid_percent: u32,
    pub ready_percent: u32,
}

/// Phases cycled through, so a run sees full throughput, heavy stalls and everything
/// between.
pub const PHASES: [Traffic; 6] = [
    Traffic { valid_percent: 100, ready_percent: 100 },
    Traffic { valid_percent: 70, ready_percent: 90 },
    Traffic { valid_percent: 100, ready_percent: 30 },
    Traffic { valid_percent: 20, ready_percent: 100 },
    Traffic { valid_percent: 50, ready_percent: 50 },
    Traffic { valid_percent: 95, ready_percent: 5 },
];

/// One cycle of driven handshake signals around a transaction `T`.
#[derive(Clone, Debug, PartialEq)]
pub struct Drive<T> {
    pub in_valid: bool,
    pub txn: T,
    pub out_ready: bool,
}

pub struct Driver<T> {
    rng: SplitMix64,
    held: Option<T>,
    cycle: u64,
    phase_len: u64,
}

impl<T: Clone> Driver<T> {
    /// `phase_len` cycles per traffic phase.
    pub fn new(seed: u64, phase_len: u64) -> Self {
        Driver { rng: SplitMix64::new(seed), held: None, cycle: 0, phase_len: phase_len.max(1) }
    }

    pub fn traffic(&self) -> Traffic {
        PHASES[((self.cycle / self.phase_len) as usize) % PHASES.len()]
    }

    /// The signals for the next cycle; `gen` makes a fresh random transaction.
    pub fn next(&mut self, mut gen: impl FnMut(&mut SplitMix64) -> T) -> Drive<T> {
        let tr = self.traffic();
        let out_ready = self.rng.chance(tr.ready_percent);
        let (in_valid, txn) = match &self.held {
            Some(t) => (true, t.clone()),
            None => {
                let offer = self.rng.chance(tr.valid_percent);
                let t = gen(&mut self.rng);
                if offer {
                    self.held = Some(t.clone());
                }
                (offer, t)
            }
        };
        self.cycle += 1;
        Drive { in_valid, txn, out_ready }
    }

    /// Tells the driver whether `in_ready_o` was high in the cycle just driven.
    pub fn observe(&mut self, in_ready: bool) {
        if in_ready {
            self.held = None;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holds_until_accepted() {
        let mut d: Driver<u64> = Driver::new(7, 1000);
        let mut n = 0;
        let first = loop {
            let s = d.next(|r| r.next_u64());
            if s.in_valid {
                break s.txn;
            }
            d.observe(false);
            n += 1;
            assert!(n < 100);
        };
        d.observe(false);
        for _ in 0..5 {
            let s = d.next(|r| r.next_u64());
            assert!(s.in_valid);
            assert_eq!(s.txn, first);
            d.observe(false);
        }
        d.next(|r| r.next_u64());
        d.observe(true);
        let s = d.next(|r| r.next_u64());
        assert!(!s.in_valid || s.txn != first);
    }
}
