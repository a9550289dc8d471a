//! Termination requests (SIGINT, SIGTERM, SIGHUP) without signal handlers.
//!
//! [`StopSignal::install`] blocks those signals in the calling thread (call it
//! first in `main`, before any thread exists, so every thread inherits the
//! mask) and opens a non-blocking signalfd. The loop checks
//! [`StopSignal::requested`] — one `read` that does not allocate or lock —
//! once per wake-up. A blocked signal never interrupts a wait, so the loops
//! see no `EINTR`, and std's `Command` clears the mask for children.

use nix::sys::signal::{SigSet, Signal};
use nix::sys::signalfd::{SfdFlags, SignalFd};

use crate::error::RuntimeError;

/// A pending-termination check.
#[derive(Debug)]
pub struct StopSignal {
    fd: SignalFd,
    seen: Option<Signal>,
}

impl StopSignal {
    /// Block SIGINT, SIGTERM and SIGHUP and watch them through a signalfd.
    pub fn install() -> Result<StopSignal, RuntimeError> {
        let mut mask = SigSet::empty();
        mask.add(Signal::SIGINT);
        mask.add(Signal::SIGTERM);
        mask.add(Signal::SIGHUP);
        mask.thread_block()
            .map_err(|e| RuntimeError::os("block termination signals", e))?;
        let fd = SignalFd::with_flags(&mask, SfdFlags::SFD_NONBLOCK | SfdFlags::SFD_CLOEXEC)
            .map_err(|e| RuntimeError::os("open signalfd", e))?;
        Ok(StopSignal { fd, seen: None })
    }

    /// The first termination signal received so far, if any.
    pub fn requested(&mut self) -> Option<Signal> {
        if self.seen.is_none() {
            if let Ok(Some(info)) = self.fd.read_signal() {
                self.seen = Signal::try_from(info.ssi_signo as i32).ok();
            }
        }
        self.seen
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_raised_sigterm_is_seen_not_delivered() {
        let mut s = StopSignal::install().expect("signalfd");
        assert_eq!(s.requested(), None);
        // The test harness runs tests in threads; raise() targets this thread.
        nix::sys::signal::raise(Signal::SIGTERM).expect("raise");
        assert_eq!(s.requested(), Some(Signal::SIGTERM));
        assert_eq!(s.requested(), Some(Signal::SIGTERM));
    }
}
