//! Real-time settings where permitted: SCHED_FIFO priority, CPU affinity,
//! `mlockall` with the stack pre-faulted, `/dev/cpu_dma_latency`, and the parent-death signal. Each
//! setting that the system refuses (no CAP_SYS_NICE, a container, a CPU that
//! does not exist) is reported once through [`WarnOnce`] and the process
//! runs on without it.

use std::fs::File;
use std::io::Write;

use nix::errno::Errno;
use nix::sched::{sched_setaffinity, CpuSet};
use nix::sys::mman::{mlockall, MlockAllFlags};
use nix::sys::signal::Signal;
use nix::unistd::Pid;

/// Warns about each refused setting only the first time.
#[derive(Debug, Default)]
pub struct WarnOnce {
    warned: Vec<&'static str>,
}

impl WarnOnce {
    /// Log `what` failed with `err` at WARN, once per `what`.
    pub fn warn(&mut self, what: &'static str, err: impl core::fmt::Display) {
        if !self.warned.contains(&what) {
            self.warned.push(what);
            tracing::warn!(setting = what, error = %err, "real-time setting not applied; running without it");
        }
    }

    /// True once anything was refused.
    pub fn any(&self) -> bool {
        !self.warned.is_empty()
    }
}

/// Lock all current and future pages in memory (no page faults in the loop).
/// Every mapped page is faulted in at once: the whole executable and every
/// shared-memory segment a process maps become resident (≈ 25–45 MiB per
/// process of the graph).
pub fn lock_memory() -> Result<(), Errno> {
    mlockall(MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE)
}

/// Lock every page of the process once it is touched
/// (`MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT`): nothing that was resident is
/// ever paged out, and pages are not faulted in ahead of use, so a process
/// keeps only what it uses resident. What the frame loop touches is
/// touched in warm-up (the stack by [`prefault_stack`]); `hexacue bench
/// jitter` reports the page faults during the measurement.
#[allow(unsafe_code)]
pub fn lock_memory_on_fault() -> Result<(), Errno> {
    // SAFETY: mlockall takes only flags and touches no memory of ours.
    let rc = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE | libc::MCL_ONFAULT) };
    if rc == 0 {
        Ok(())
    } else {
        Err(Errno::last())
    }
}

/// Stack a process pre-faults at start: far more than any frame uses.
pub const PREFAULT_STACK_BYTES: usize = 512 * 1024;

/// Touch [`PREFAULT_STACK_BYTES`] of the calling thread's stack, so that
/// with `mlockall(MCL_CURRENT | MCL_FUTURE)` those pages are resident and
/// locked before the first frame (no page fault in the loop).
#[inline(never)]
pub fn prefault_stack() -> u8 {
    let mut block = [0u8; PREFAULT_STACK_BYTES];
    // Write every page through black_box so the optimizer keeps the array.
    for i in (0..PREFAULT_STACK_BYTES).step_by(4096) {
        block[i] = std::hint::black_box(i as u8);
    }
    std::hint::black_box(&block)[PREFAULT_STACK_BYTES - 4096]
}

/// Pin `pid` (0 = this thread) to `cpus`.
pub fn set_affinity(pid: i32, cpus: &[usize]) -> Result<(), Errno> {
    let mut set = CpuSet::new();
    for &c in cpus {
        set.set(c)?;
    }
    sched_setaffinity(Pid::from_raw(pid), &set)
}

/// Run `pid` (0 = this thread) under SCHED_FIFO at `priority` (1–99);
/// priority 0 puts it back to SCHED_OTHER.
#[allow(unsafe_code)]
pub fn set_fifo_priority(pid: i32, priority: u8) -> Result<(), Errno> {
    let policy = if priority == 0 {
        libc::SCHED_OTHER
    } else {
        libc::SCHED_FIFO
    };
    let param = libc::sched_param {
        sched_priority: i32::from(priority.min(99)),
    };
    // SAFETY: `param` is a valid, initialized sched_param that outlives the
    // call; sched_setscheduler only reads it.
    let rc = unsafe { libc::sched_setscheduler(pid, policy, &param) };
    if rc == 0 {
        Ok(())
    } else {
        Err(Errno::last())
    }
}

/// Ask the kernel to send `signal` to this process when its parent dies.
/// Returns false when the parent is already gone (the caller should exit).
pub fn die_with_parent(signal: Signal, expected_parent: i32) -> Result<bool, Errno> {
    nix::sys::prctl::set_pdeathsig(signal)?;
    Ok(nix::unistd::getppid().as_raw() == expected_parent)
}

/// Hold `/dev/cpu_dma_latency` at 0 µs while the returned file is open: the
/// CPUs stop entering deep idle states, which halves the wake-up cost of a
/// hop on a VM (see docs/graph.md).
pub fn hold_cpu_dma_latency_zero() -> std::io::Result<File> {
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/cpu_dma_latency")?;
    f.write_all(&0i32.to_ne_bytes())?;
    Ok(f)
}

/// The settings a process applies to itself at start (`--rt-priority`,
/// `--cpus`, `--mlockall`).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RtRequest {
    /// SCHED_FIFO priority, 1–99; `None` leaves the policy alone.
    pub priority: Option<u8>,
    /// CPUs to pin to; empty leaves the affinity alone.
    pub cpus: Vec<usize>,
    /// Lock memory: on fault ([`lock_memory_on_fault`]), or every mapped
    /// page at once ([`lock_memory`]) when the environment variable
    /// `HEXACUE_MLOCKALL_ALL` is set.
    pub mlockall: bool,
}

impl RtRequest {
    /// Apply to the calling process (thread), warning once per refusal.
    pub fn apply_self(&self, warn: &mut WarnOnce) {
        if !self.cpus.is_empty() {
            if let Err(e) = set_affinity(0, &self.cpus) {
                warn.warn("cpu affinity", e);
            }
        }
        if let Some(p) = self.priority {
            if let Err(e) = set_fifo_priority(0, p) {
                warn.warn("SCHED_FIFO priority", e);
            }
        }
        if self.mlockall {
            let lock = if std::env::var_os("HEXACUE_MLOCKALL_ALL").is_some() {
                lock_memory()
            } else {
                lock_memory_on_fault()
            };
            match lock {
                Ok(()) => {
                    prefault_stack();
                }
                Err(e) => warn.warn("mlockall", e),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn warn_once_remembers_each_setting() {
        let mut w = WarnOnce::default();
        assert!(!w.any());
        w.warn("mlockall", "EPERM");
        w.warn("mlockall", "EPERM");
        assert_eq!(w.warned.len(), 1);
        assert!(w.any());
    }

    #[test]
    fn affinity_to_a_missing_cpu_is_refused_not_fatal() {
        assert!(set_affinity(0, &[4096]).is_err());
        // Priority 0 = SCHED_OTHER is always allowed.
        set_fifo_priority(0, 0).expect("SCHED_OTHER");
    }
}
