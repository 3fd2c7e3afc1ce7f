//! The progress bar on stderr (only on a terminal).

use pnf_sim::trials::TrialRow;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// A one-line progress bar on stderr: done, rate, ETA, contacts so far.
pub(super) struct Progress {
    total: u64,
    show: bool,
    done: AtomicU64,
    contacts: AtomicU64,
    started: Instant,
    last_draw: Mutex<Option<Instant>>,
}

impl Progress {
    pub(super) fn new(total: u64, show: bool) -> Self {
        Progress {
            total,
            show,
            done: AtomicU64::new(0),
            contacts: AtomicU64::new(0),
            started: Instant::now(),
            last_draw: Mutex::new(None),
        }
    }

    pub(super) fn update(&self, row: &TrialRow) {
        let done = self.done.fetch_add(1, Ordering::SeqCst) + 1;
        let contacts = self.contacts.fetch_add(row.contacts, Ordering::SeqCst) + row.contacts;
        if !self.show {
            return;
        }
        let Ok(mut last) = self.last_draw.lock() else {
            return;
        };
        let now = Instant::now();
        if done < self.total && last.is_some_and(|t| now - t < Duration::from_millis(100)) {
            return;
        }
        *last = Some(now);
        self.draw(done, contacts);
    }

    fn draw(&self, done: u64, contacts: u64) {
        let elapsed = self.started.elapsed().as_secs_f64();
        let rate = done as f64 / elapsed.max(1e-9);
        let eta = (self.total - done.min(self.total)) as f64 / rate.max(1e-9);
        let width = 30usize;
        let filled = (width as u64 * done / self.total.max(1)) as usize;
        eprint!(
            "\r[{}{}] {done}/{} runs  {rate:.1} runs/s  ETA {eta:.0} s  contacts {contacts}  ",
            "#".repeat(filled),
            ".".repeat(width - filled),
            self.total
        );
    }

    pub(super) fn finish(&self) {
        if self.show {
            eprint!("\r{}\r", " ".repeat(90));
        }
    }
}
