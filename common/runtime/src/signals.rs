//! Termination requests (SIGINT, SIGTERM, SIGHUP) and injected faults
//! (SIGUSR1, SIGUSR2) without signal handlers.
//!
//! [`StopSignal::install`] blocks those signals in the calling thread (call it
//! first, before any thread exists, so every thread inherits the mask) and
//! opens a non-blocking signalfd. The loop checks [`StopSignal::requested`] —
//! `read`s that do not allocate or lock — once per wake-up. A blocked signal
//! never interrupts a wait, so the loops see no `EINTR` from these, and std's
//! `Command` clears the mask for children.
//!
//! Fault injection (`hexacue run --inject`, or by hand): **SIGUSR1** makes
//! the process fail as a crash of its own would (its loop returns an error,
//! exit status 1); **SIGUSR2** makes it publish poisoned (NaN) values for the
//! number of milliseconds in the signal's value (`sigqueue`), 1000 ms for a
//! plain `kill -USR2`.

use nix::sys::signal::{SigSet, Signal};
use nix::sys::signalfd::{SfdFlags, SignalFd};

use crate::error::RuntimeError;
use crate::time::monotonic_ns;

/// How long a plain SIGUSR2 poisons the output, ms.
pub const DEFAULT_POISON_MS: u64 = 1000;

/// Pending termination and fault-injection requests.
#[derive(Debug)]
pub struct StopSignal {
    fd: SignalFd,
    seen: Option<Signal>,
    exit_requested: bool,
    poison_until_ns: u64,
}

impl StopSignal {
    /// Block SIGINT, SIGTERM, SIGHUP, SIGUSR1 and SIGUSR2 and watch them
    /// through a signalfd.
    pub fn install() -> Result<StopSignal, RuntimeError> {
        let mut mask = SigSet::empty();
        for s in [
            Signal::SIGINT,
            Signal::SIGTERM,
            Signal::SIGHUP,
            Signal::SIGUSR1,
            Signal::SIGUSR2,
        ] {
            mask.add(s);
        }
        mask.thread_block()
            .map_err(|e| RuntimeError::os("block termination signals", e))?;
        let fd = SignalFd::with_flags(&mask, SfdFlags::SFD_NONBLOCK | SfdFlags::SFD_CLOEXEC)
            .map_err(|e| RuntimeError::os("open signalfd", e))?;
        Ok(StopSignal {
            fd,
            seen: None,
            exit_requested: false,
            poison_until_ns: 0,
        })
    }

    /// The first termination signal received so far, if any (and take in
    /// any injection request that arrived).
    pub fn requested(&mut self) -> Option<Signal> {
        while let Ok(Some(info)) = self.fd.read_signal() {
            match Signal::try_from(info.ssi_signo as i32) {
                Ok(Signal::SIGUSR1) => self.exit_requested = true,
                Ok(Signal::SIGUSR2) => {
                    let ms = match u64::try_from(info.ssi_int) {
                        Ok(ms) if ms > 0 => ms,
                        _ => DEFAULT_POISON_MS,
                    };
                    self.poison_until_ns = monotonic_ns() + ms * 1_000_000;
                }
                Ok(s) => {
                    self.seen.get_or_insert(s);
                }
                Err(_) => {}
            }
        }
        self.seen
    }

    /// A SIGUSR1 asked the process to fail.
    pub fn exit_requested(&self) -> bool {
        self.exit_requested
    }

    /// A SIGUSR2 asked for poisoned output until later than `now_ns`.
    pub fn poisoned(&self, now_ns: u64) -> bool {
        now_ns < self.poison_until_ns
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raised_signals_are_seen_not_delivered() {
        let mut s = StopSignal::install().expect("signalfd");
        assert_eq!(s.requested(), None);
        // The test harness runs tests in threads; raise() targets this thread.
        nix::sys::signal::raise(Signal::SIGUSR2).expect("raise");
        assert_eq!(s.requested(), None);
        assert!(s.poisoned(monotonic_ns()));
        assert!(!s.poisoned(monotonic_ns() + 2 * DEFAULT_POISON_MS * 1_000_000));
        assert!(!s.exit_requested());
        nix::sys::signal::raise(Signal::SIGUSR1).expect("raise");
        assert_eq!(s.requested(), None);
        assert!(s.exit_requested());
        nix::sys::signal::raise(Signal::SIGTERM).expect("raise");
        assert_eq!(s.requested(), Some(Signal::SIGTERM));
        assert_eq!(s.requested(), Some(Signal::SIGTERM));
    }
}
