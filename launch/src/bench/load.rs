//! The built-in CPU load of `hexacue bench jitter --stress N` (when
//! stress-ng is not installed): N threads, thread k pinned to CPU
//! k mod CPUs, each spinning on integer arithmetic at normal priority until
//! the process gets SIGTERM.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::Result;
use hexacue_runtime::rt::set_affinity;
use hexacue_runtime::signals::StopSignal;

/// `hexacue bench load` (hidden).
#[derive(Debug, Clone, clap::Args)]
pub struct LoadArgs {
    /// Busy threads.
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=256))]
    pub workers: u32,
}

/// Spin until SIGTERM/SIGINT.
pub fn run(a: &LoadArgs) -> Result<()> {
    let mut stop_signal = StopSignal::install()?;
    let _ = hexacue_runtime::process::set_process_name("hexacue-load");
    let cpus = std::thread::available_parallelism().map_or(2, |n| n.get());
    let stop = Arc::new(AtomicBool::new(false));
    let threads: Vec<_> = (0..a.workers as usize)
        .map(|k| {
            let s = stop.clone();
            std::thread::spawn(move || {
                let _ = set_affinity(0, &[k % cpus]);
                let mut x = 1u64;
                while !s.load(Ordering::Relaxed) {
                    for _ in 0..100_000 {
                        x = std::hint::black_box(
                            x.wrapping_mul(6364136223846793005).wrapping_add(1),
                        );
                    }
                }
            })
        })
        .collect();
    while stop_signal.requested().is_none() {
        std::thread::sleep(Duration::from_millis(50));
    }
    stop.store(true, Ordering::Relaxed);
    for t in threads {
        let _ = t.join();
    }
    Ok(())
}
