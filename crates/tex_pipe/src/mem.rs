//! The memory model (docs/ARCHITECTURE.md section 13.1): a queue of line requests, a fixed
//! latency, and one return bus of `beat_bytes` per cycle, in order.

use serde::Serialize;
use std::collections::VecDeque;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct MemConfig {
    /// Cycles from acceptance of a request to its first beat.
    pub latency: u64,
    /// Bytes returned per cycle.
    pub beat_bytes: u64,
    /// Requests outstanding at most.
    pub queue: usize,
}

impl Default for MemConfig {
    fn default() -> Self {
        MemConfig { latency: 100, beat_bytes: 16, queue: 16 }
    }
}

/// One returned beat: which line, which beat of it, and whether it is the last.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Beat {
    pub line: u64,
    pub index: u64,
    pub last: bool,
}

#[derive(Clone, Debug)]
pub struct Memory {
    cfg: MemConfig,
    /// (line, first beat cycle) in request order.
    pending: VecDeque<(u64, u64)>,
    bus_free: u64,
    pub bytes: u64,
    pub requests: u64,
    pub busy_cycles: u64,
}

impl Memory {
    pub fn new(cfg: MemConfig) -> Memory {
        Memory { cfg, pending: VecDeque::new(), bus_free: 0, bytes: 0, requests: 0, busy_cycles: 0 }
    }

    pub fn beats_per_line(&self) -> u64 {
        (tex_cache::LINE_TEXELS * tex_cache::TEXEL_BYTES).div_ceil(self.cfg.beat_bytes)
    }

    /// `mem_req_ready`: a request may be accepted this cycle.
    pub fn ready(&self) -> bool {
        self.pending.len() < self.cfg.queue
    }

    /// The beat presented during cycle `now`, if any.
    pub fn beat(&self, now: u64) -> Option<Beat> {
        let &(line, first) = self.pending.front()?;
        if now < first {
            return None;
        }
        let index = now - first;
        Some(Beat { line, index, last: index + 1 == self.beats_per_line() })
    }

    /// Clock edge ending cycle `now`: accept `req` (if ready) and retire the beat shown.
    pub fn tick(&mut self, now: u64, req: Option<u64>) {
        if let Some(b) = self.beat(now) {
            self.busy_cycles += 1;
            self.bytes += self.cfg.beat_bytes;
            if b.last {
                self.pending.pop_front();
            }
        }
        if let Some(line) = req {
            debug_assert!(self.ready());
            let first = (now + self.cfg.latency).max(self.bus_free);
            self.bus_free = first + self.beats_per_line();
            self.pending.push_back((line, first));
            self.requests += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn latency_bandwidth_and_order() {
        let mut m = Memory::new(MemConfig { latency: 10, beat_bytes: 64, queue: 2 });
        assert_eq!(m.beats_per_line(), 4);
        m.tick(0, Some(7));
        m.tick(1, Some(9));
        assert!(!m.ready());
        let mut seen = vec![];
        for t in 2..40 {
            if let Some(b) = m.beat(t) {
                seen.push((t, b.line, b.index));
            }
            m.tick(t, None);
        }
        // Line 7: beats at 10..13; line 9 waits for the bus: 14..17.
        assert_eq!(seen.first(), Some(&(10, 7, 0)));
        assert_eq!(seen[4], (14, 9, 0));
        assert_eq!(seen.len(), 8);
        assert_eq!(m.bytes, 512);
        assert!(m.ready());
    }
}
