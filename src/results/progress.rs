//! Progress of a run: a bar on a terminal (cycles, cycles/s, ETA), plain periodic lines
//! otherwise, nothing with `--quiet`. An [`Observer`], so the loop stays free of I/O.

use crate::swarm::contract::Execution;
use crate::swarm::contract::Observer;
use crate::swarm::contract::SwarmView;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

pub struct Progress {
    bar: Option<ProgressBar>,
    plain: bool,
    total: u64,
    start: Instant,
    last_line: Instant,
    every: Duration,
}

impl Progress {
    pub fn new(total: u64, quiet: bool) -> Progress {
        let terminal = std::io::stderr().is_terminal();
        let bar = (!quiet && terminal).then(|| {
            let b = ProgressBar::new(total);
            b.set_style(
                ProgressStyle::with_template(
                    "{bar:40.cyan/blue} {pos:>9}/{len} cycles  {per_sec:>14}  ETA {eta}  {msg}",
                )
                .expect("valid template"),
            );
            b
        });
        let now = Instant::now();
        Progress {
            bar,
            plain: !quiet && !terminal,
            total,
            start: now,
            last_line: now,
            every: Duration::from_secs(10),
        }
    }
}

impl Observer for Progress {
    fn end(&mut self, _s: &dyn SwarmView, _e: &Execution) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }

    fn cycle(&mut self, s: &dyn SwarmView) {
        let t = s.cycle();
        if !t.is_multiple_of(1000) && t != self.total {
            return;
        }
        if let Some(b) = &self.bar {
            b.set_position(t);
            b.set_message(format!("passings {}", s.totals().passings));
        } else if self.plain && (self.last_line.elapsed() >= self.every || t == self.total) {
            self.last_line = Instant::now();
            let el = self.start.elapsed().as_secs_f64();
            let rate = t as f64 / el.max(1e-9);
            let eta = (self.total - t) as f64 / rate.max(1e-9);
            eprintln!(
                "cycle {t}/{} ({:.0}%), {rate:.0} cycles/s, ETA {eta:.0} s, gate passings {}",
                self.total,
                100.0 * t as f64 / self.total as f64,
                s.totals().passings
            );
        }
    }
}
