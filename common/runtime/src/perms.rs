//! Who may write a graph's iceoryx2 files.
//!
//! iceoryx2 0.10 creates its shared memory (`/dev/shm/<prefix>_…`), its
//! event sockets and its static service and node files (under
//! `/tmp/iceoryx2/`) for the owner only (`0600`, directories `0750`) —
//! except the graph's global management segment
//! (`/dev/shm/<prefix>_…_node.<version>.global_mgmt`, a node counter),
//! which it creates with `enable_global_access` and then `fchmod`s to
//! `0666`: any user of the machine could write it. A umask cannot help
//! there (an explicit `fchmod` ignores it), so [`Graph::join`] sets the
//! umask to `0022` (nothing the process creates afterwards is group- or
//! world-writable) and then takes the group and world write bits off every
//! file and directory of the graph that this user owns
//! ([`restrict_graph_files`]). Another user can then neither join the graph
//! nor write its memory. [`writable_by_others`] lists what still is (the
//! tests check it is nothing after a run).
//!
//! [`Graph::join`]: crate::graph::Graph::join

use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};

use nix::sys::stat::Mode;

use crate::cleanup::graph_files;

/// Group and world write bits.
const OTHERS_WRITE: u32 = 0o022;

/// Set the process umask to `0022` (idempotent).
pub fn set_umask() {
    nix::sys::stat::umask(Mode::from_bits_truncate(0o022));
}

/// Every file and directory of graph `prefix` (the graph's files and
/// everything inside its directories).
fn all_graph_paths(prefix: &str) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for p in graph_files(prefix) {
        walk(&p, &mut out);
    }
    out
}

fn walk(p: &Path, out: &mut Vec<PathBuf>) {
    out.push(p.to_path_buf());
    if p.symlink_metadata().is_ok_and(|m| m.is_dir()) {
        if let Ok(entries) = std::fs::read_dir(p) {
            for e in entries.flatten() {
                walk(&e.path(), out);
            }
        }
    }
}

/// Take the group and world write bits off every file of graph `prefix`
/// owned by this user; returns how many were changed. A file that vanishes
/// meanwhile is skipped.
pub fn restrict_graph_files(prefix: &str) -> usize {
    // `/proc/self` belongs to the process's effective user.
    let Ok(uid) = std::fs::metadata("/proc/self").map(|m| m.uid()) else {
        return 0;
    };
    let mut changed = 0;
    for p in all_graph_paths(prefix) {
        let Ok(m) = p.symlink_metadata() else {
            continue;
        };
        if m.uid() != uid || m.file_type().is_symlink() || m.mode() & OTHERS_WRITE == 0 {
            continue;
        }
        let mode = m.mode() & 0o7777 & !OTHERS_WRITE;
        if std::fs::set_permissions(&p, std::fs::Permissions::from_mode(mode)).is_ok() {
            changed += 1;
        }
    }
    changed
}

/// Files and directories of graph `prefix` that a group member or any user
/// could write, with their modes.
pub fn writable_by_others(prefix: &str) -> Vec<(PathBuf, u32)> {
    all_graph_paths(prefix)
        .into_iter()
        .filter_map(|p| {
            let m = p.symlink_metadata().ok()?;
            (!m.file_type().is_symlink() && m.mode() & OTHERS_WRITE != 0)
                .then_some((p, m.mode() & 0o7777))
        })
        .collect()
}
