//! One process's handle on a graph: the iceoryx2 config with the graph's
//! prefix, its node, and the service names.
//!
//! Isolation: every graph has a prefix (`[graph] prefix` of the launch file
//! or `--prefix`). It becomes the iceoryx2 `global.prefix` (`<prefix>_`), so
//! all shared-memory and lock files of the graph start with it and two graphs
//! (or two tests) never see each other, and it is the first component of
//! every service name (`<prefix>/leg_command`).

use iceoryx2::config::Config as IoxConfig;
use iceoryx2::prelude::*;

use crate::error::RuntimeError;

/// The default graph prefix.
pub const DEFAULT_PREFIX: &str = "hexacue";

/// Check that `prefix` is 1–32 characters of `[A-Za-z0-9_-]`.
pub fn validate_prefix(prefix: &str) -> Result<(), RuntimeError> {
    let ok = !prefix.is_empty()
        && prefix.len() <= 32
        && prefix
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if ok {
        Ok(())
    } else {
        Err(RuntimeError::BadPrefix {
            prefix: prefix.to_string(),
            allowed: "1 to 32 characters from A-Z a-z 0-9 _ -",
        })
    }
}

/// The iceoryx2 file-name prefix of a graph: `<prefix>_`.
pub fn file_prefix(prefix: &str) -> String {
    format!("{prefix}_")
}

/// iceoryx2 config of the graph `prefix`.
pub fn iox_config(prefix: &str) -> Result<IoxConfig, RuntimeError> {
    validate_prefix(prefix)?;
    let mut cfg = IoxConfig::default();
    let p = file_prefix(prefix);
    cfg.global.prefix = FileName::new(p.as_bytes())
        .map_err(|e| RuntimeError::setup(format!("use iceoryx2 prefix `{p}`"), e))?;
    Ok(cfg)
}

/// A node on a graph.
#[derive(Debug)]
pub struct Graph {
    prefix: String,
    name: String,
    config: IoxConfig,
    node: Node<ipc::Service>,
}

impl Graph {
    /// Create the node `node_name` on the graph `prefix`. iceoryx2's own
    /// signal handling is disabled: processes use [`crate::signals`].
    /// Sets the process umask to `0022` and takes the group and world write
    /// bits off the graph's files ([`crate::perms`]: iceoryx2 makes the
    /// graph's management segment world-writable).
    pub fn join(prefix: &str, node_name: &str) -> Result<Graph, RuntimeError> {
        let config = iox_config(prefix)?;
        crate::perms::set_umask();
        let name = NodeName::new(node_name)
            .map_err(|e| RuntimeError::setup(format!("use node name `{node_name}`"), e))?;
        let node = NodeBuilder::new()
            .name(&name)
            .config(&config)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| RuntimeError::setup(format!("create node `{node_name}`"), e))?;
        crate::perms::restrict_graph_files(prefix);
        Ok(Graph {
            prefix: prefix.to_string(),
            name: node_name.to_string(),
            config,
            node,
        })
    }

    /// The graph prefix.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// This node's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The iceoryx2 config (with the graph's prefix).
    pub fn config(&self) -> &IoxConfig {
        &self.config
    }

    /// The iceoryx2 node.
    pub fn node(&self) -> &Node<ipc::Service> {
        &self.node
    }

    /// Names of the processes that have a status topic on this graph
    /// (`<prefix>/status/<name>` publish-subscribe services), sorted.
    pub fn status_topic_names(&self) -> Result<Vec<String>, RuntimeError> {
        let head = format!("{}/status/", self.prefix);
        let mut names = Vec::new();
        ipc::Service::list(&self.config, |details| {
            let s = &details.static_details;
            let pubsub = matches!(
                s.messaging_pattern(),
                iceoryx2::service::static_config::messaging_pattern::MessagingPattern::PublishSubscribe(_)
            );
            if pubsub {
                if let Some(rest) = s.name().as_str().strip_prefix(&head) {
                    names.push(rest.to_string());
                }
            }
            CallbackProgression::Continue
        })
        .map_err(|e| RuntimeError::setup(format!("list the services of graph {}", self.prefix), e))?;
        names.sort();
        names.dedup();
        Ok(names)
    }

    /// `<prefix>/<suffix>` as a service name.
    pub fn service_name(&self, suffix: &str) -> Result<ServiceName, RuntimeError> {
        let full = format!("{}/{}", self.prefix, suffix);
        ServiceName::new(&full)
            .map_err(|e| RuntimeError::setup(format!("use service name `{full}`"), e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefixes_are_checked() {
        assert!(validate_prefix("hexacue").is_ok());
        assert!(validate_prefix("t_123-x").is_ok());
        assert!(validate_prefix("").is_err());
        assert!(validate_prefix("a/b").is_err());
        assert!(validate_prefix(&"x".repeat(33)).is_err());
        assert!(iox_config("ok_1").is_ok());
    }
}
