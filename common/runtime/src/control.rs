//! The supervisor's control service (`<prefix>/control`, request-response):
//! engage, park, e-stop, reset and status requests from `hexacue ctl` and
//! the launcher. The kinematics process polls the server once per wake-up
//! (at least every frame), so a request is answered within a frame or two.

use core::time::Duration;

use hexacue_common::wire::{ControlCommand, ControlRequest, ControlResponse, CONTROL_SERVICE};
use iceoryx2::port::client::Client;
use iceoryx2::port::server::Server;
use iceoryx2::prelude::*;

use crate::error::RuntimeError;
use crate::graph::Graph;
use crate::time::monotonic_ns;

type RrFactory = iceoryx2::service::port_factory::request_response::PortFactory<
    ipc::Service,
    ControlRequest,
    (),
    ControlResponse,
    (),
>;

fn open(graph: &Graph) -> Result<RrFactory, RuntimeError> {
    let name = graph.service_name(CONTROL_SERVICE)?;
    graph
        .node()
        .service_builder(&name)
        .request_response::<ControlRequest, ControlResponse>()
        .max_servers(2)
        .max_clients(8)
        .max_nodes(16)
        .max_active_requests_per_client(2)
        .open_or_create()
        .map_err(|e| RuntimeError::setup(format!("open request-response service {name}"), e))
}

/// Server side (the kinematics process).
#[derive(Debug)]
pub struct ControlServer {
    server: Server<ipc::Service, ControlRequest, (), ControlResponse, ()>,
}

impl ControlServer {
    /// Serve the graph's control service.
    pub fn create(graph: &Graph) -> Result<Self, RuntimeError> {
        let server = open(graph)?
            .server_builder()
            .create()
            .map_err(|e| RuntimeError::setup("create control server", e))?;
        Ok(ControlServer { server })
    }

    /// Answer every pending request: `handle` gets the command (`None` for an
    /// unknown code) and returns the response. Returns how many were served.
    pub fn serve(
        &self,
        mut handle: impl FnMut(Option<ControlCommand>) -> ControlResponse,
    ) -> Result<usize, RuntimeError> {
        let mut n = 0;
        while let Some(active) = self.server.receive().map_err(RuntimeError::receive)? {
            // iceoryx2 0.10 allocates an `Arc` per received request.
            crate::ports::note_loan();
            let cmd = ControlCommand::from_code(active.payload().command);
            let response = handle(cmd);
            // A client that gave up is no error of ours.
            crate::ports::note_loan();
            let _ = active.send_copy(response);
            n += 1;
        }
        Ok(n)
    }
}

/// Client side (`hexacue ctl`, the launcher).
#[derive(Debug)]
pub struct ControlClient {
    client: Client<ipc::Service, ControlRequest, (), ControlResponse, ()>,
    prefix: String,
}

impl ControlClient {
    /// A client of the graph's control service.
    pub fn create(graph: &Graph) -> Result<Self, RuntimeError> {
        let client = open(graph)?
            .client_builder()
            .create()
            .map_err(|e| RuntimeError::setup("create control client", e))?;
        Ok(ControlClient {
            client,
            prefix: graph.prefix().to_string(),
        })
    }

    /// Send `command` and wait up to `timeout` for the answer.
    pub fn request(
        &self,
        command: ControlCommand,
        timeout: Duration,
    ) -> Result<ControlResponse, RuntimeError> {
        let pending = self
            .client
            .send_copy(ControlRequest {
                command: command.code(),
                reserved: 0,
            })
            .map_err(RuntimeError::send)?;
        let end = monotonic_ns() + timeout.as_nanos() as u64;
        loop {
            if let Some(r) = pending.receive().map_err(RuntimeError::receive)? {
                return Ok(*r.payload());
            }
            if monotonic_ns() >= end {
                return Err(if pending.number_of_server_connections() == 0 {
                    RuntimeError::NoControlServer {
                        prefix: self.prefix.clone(),
                    }
                } else {
                    RuntimeError::ControlTimeout {
                        timeout_ms: timeout.as_millis() as u64,
                    }
                });
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}
