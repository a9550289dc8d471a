//! Stale iceoryx2 resources and the files of a graph.
//!
//! iceoryx2 notices a dead process only when someone looks: every node holds
//! a file lock, and `Node::list` reports a node whose lock is gone as
//! [`NodeState::Dead`]. [`cleanup_dead_nodes`] looks and removes what such
//! nodes left (the launcher calls it at start and after every death); it
//! never touches files of live nodes (deleting those by hand corrupts the
//! services).

use std::path::{Path, PathBuf};

use iceoryx2::prelude::*;

use crate::error::RuntimeError;
use crate::graph::{file_prefix, iox_config};

/// Nodes of a graph by state, after a cleanup pass.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NodeCensus {
    /// Nodes whose process is alive.
    pub alive: usize,
    /// Dead nodes whose resources were removed.
    pub cleaned: usize,
    /// Dead nodes that could not be cleaned (another process is at it, or
    /// permissions).
    pub dead_left: usize,
    /// Nodes that could not be inspected.
    pub other: usize,
}

/// List the nodes of graph `prefix` and remove the stale resources of the
/// dead ones.
pub fn cleanup_dead_nodes(prefix: &str) -> Result<NodeCensus, RuntimeError> {
    let cfg = iox_config(prefix)?;
    let mut census = NodeCensus::default();
    Node::<ipc::Service>::list(&cfg, |state| {
        match state {
            NodeState::Alive(_) => census.alive += 1,
            NodeState::Dead(view) => match view.try_remove_stale_resources() {
                Ok(()) => census.cleaned += 1,
                Err(_) => census.dead_left += 1,
            },
            NodeState::Inaccessible(_) | NodeState::Undefined(_) => census.other += 1,
        }
        CallbackProgression::Continue
    })
    .map_err(|e| RuntimeError::setup(format!("list the nodes of graph {prefix}"), e))?;
    Ok(census)
}

/// Names of the live nodes of graph `prefix`.
pub fn alive_node_names(prefix: &str) -> Result<Vec<String>, RuntimeError> {
    use iceoryx2::node::NodeView;
    let cfg = iox_config(prefix)?;
    let mut names = Vec::new();
    Node::<ipc::Service>::list(&cfg, |state| {
        if let NodeState::Alive(view) = state {
            let name = view
                .details()
                .as_ref()
                .map(|d| d.name().as_str().to_string())
                .unwrap_or_default();
            names.push(name);
        }
        CallbackProgression::Continue
    })
    .map_err(|e| RuntimeError::setup(format!("list the nodes of graph {prefix}"), e))?;
    Ok(names)
}

/// Every file of graph `prefix` in `/dev/shm` and under `/tmp/iceoryx2`
/// (what a clean stop must leave empty).
pub fn graph_files(prefix: &str) -> Vec<PathBuf> {
    let p = file_prefix(prefix);
    let mut out = Vec::new();
    collect(Path::new("/dev/shm"), &p, false, &mut out);
    collect(Path::new("/tmp/iceoryx2"), &p, true, &mut out);
    out
}

fn collect(dir: &Path, prefix: &str, recurse: bool, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let path = e.path();
        let name = e.file_name();
        let name = name.to_string_lossy();
        let is_dir = e.file_type().map(|t| t.is_dir()).unwrap_or(false);
        if name.starts_with(prefix) {
            out.push(path.clone());
        }
        if recurse && is_dir {
            collect(&path, prefix, true, out);
        }
    }
}

/// When graph `prefix` has no node left (alive or dead), remove its
/// persistent global management segment (iceoryx2 keeps one per prefix, a
/// node counter, even after every node is gone). Returns true when removed.
/// Only the owner of the prefix (the launcher, a test) calls this, after its
/// processes have exited.
pub fn remove_unused_domain(prefix: &str) -> Result<bool, RuntimeError> {
    let cfg = iox_config(prefix)?;
    let mut nodes = 0usize;
    Node::<ipc::Service>::list(&cfg, |_| {
        nodes += 1;
        CallbackProgression::Continue
    })
    .map_err(|e| RuntimeError::setup(format!("list the nodes of graph {prefix}"), e))?;
    if nodes > 0 {
        return Ok(false);
    }
    remove_segment(&cfg)
}

#[allow(unsafe_code)]
fn remove_segment(cfg: &iceoryx2::config::Config) -> Result<bool, RuntimeError> {
    // SAFETY: iceoryx2 requires that no process uses the domain. The caller
    // owns the prefix and has just seen that it has no node at all.
    unsafe { iceoryx2::testing::remove_global_mgmt_segment::<ipc::Service>(cfg) }
        .map_err(|e| RuntimeError::setup("remove the global management segment", e))
}
