//! Dev-only helpers shared by the tests and benches of every crate: the
//! counting allocator ([`counting_allocator!`]), ride fixtures ([`rides`]),
//! throw-away directories ([`TempDir`]), unique graph prefixes
//! ([`unique_prefix`]) and their clean-up ([`Domain`]).
//!
//! ```
//! let inputs = hexacue_test_support::rides::figure6_inputs(1.0);
//! assert_eq!(inputs.len(), 50);
//! ```

pub mod rides;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

pub use hexacue_common::alloc::{count_allocations, thread_allocations, CountingAlloc};

/// Install [`CountingAlloc`] as the global allocator of this test binary.
/// Counting is per thread ([`count_allocations`]), so the other tests of
/// the binary, running in parallel threads, do not disturb a count.
#[macro_export]
macro_rules! counting_allocator {
    () => {
        #[global_allocator]
        static HEXACUE_COUNTING_ALLOC: $crate::CountingAlloc = $crate::CountingAlloc;
    };
}

/// Check that the counting allocator is installed and counts on this thread
/// (a `Box` must show up); panics otherwise, so a zero count means something.
pub fn assert_allocator_counts() {
    let (n, b) = count_allocations(|| Box::new(std::hint::black_box(1u64)));
    std::hint::black_box(b);
    assert!(
        n >= 1,
        "the counting allocator is not installed in this test binary"
    );
}

/// A graph prefix no other test (or test run) uses: `<tag><pid>_<n>`.
pub fn unique_prefix(tag: &str) -> String {
    static N: AtomicU32 = AtomicU32::new(0);
    format!(
        "{tag}{}_{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    )
}

/// Removes the iceoryx2 domain of a graph prefix when dropped (after the
/// test's nodes are gone).
#[derive(Debug)]
pub struct Domain(pub String);

impl Drop for Domain {
    fn drop(&mut self) {
        let _ = hexacue_runtime::cleanup::remove_unused_domain(&self.0);
    }
}

/// A directory under the system temp dir, removed on drop.
#[derive(Debug)]
pub struct TempDir(PathBuf);

impl TempDir {
    /// Create `hexacue-<tag>-<pid>-<n>`.
    pub fn new(tag: &str) -> TempDir {
        let p = std::env::temp_dir().join(format!("hexacue-{}", unique_prefix(tag)));
        std::fs::create_dir_all(&p).expect("create a temp dir");
        TempDir(p)
    }

    /// Its path.
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
