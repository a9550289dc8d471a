//! The washout's live-parameter service (`<prefix>/washout/params`,
//! request-response): `hexacue ctl get|set|preset load` ask the washout
//! process for its `[washout]` section or send it a change. The washout
//! polls the server once per wake-up, after it has published the frame, so
//! a change is validated and swapped in between two frames: the next frame
//! is computed with the whole new section, no frame ever with part of it.

use core::time::Duration;

use hexacue_common::wire::{ParamOp, ParamRequest, ParamResponse, WASHOUT_PARAMS_SERVICE};
use iceoryx2::port::client::Client;
use iceoryx2::port::server::Server;
use iceoryx2::prelude::*;

use crate::error::RuntimeError;
use crate::graph::Graph;
use crate::time::monotonic_ns;

type RrFactory = iceoryx2::service::port_factory::request_response::PortFactory<
    ipc::Service,
    ParamRequest,
    (),
    ParamResponse,
    (),
>;

fn open(graph: &Graph) -> Result<RrFactory, RuntimeError> {
    let name = graph.service_name(WASHOUT_PARAMS_SERVICE)?;
    graph
        .node()
        .service_builder(&name)
        .request_response::<ParamRequest, ParamResponse>()
        .max_servers(2)
        .max_clients(8)
        .max_nodes(16)
        .max_active_requests_per_client(1)
        .open_or_create()
        .map_err(|e| RuntimeError::setup(format!("open request-response service {name}"), e))
}

/// Server side (the washout process).
#[derive(Debug)]
pub struct ParamServer {
    server: Server<ipc::Service, ParamRequest, (), ParamResponse, ()>,
}

impl ParamServer {
    /// Serve the graph's live-parameter service.
    pub fn create(graph: &Graph) -> Result<Self, RuntimeError> {
        let server = open(graph)?
            .server_builder()
            .create()
            .map_err(|e| RuntimeError::setup("create live-parameter server", e))?;
        Ok(ParamServer { server })
    }

    /// Answer every pending request: `handle` gets the request and writes
    /// the response in place (into shared memory). Returns how many were
    /// served. With nothing pending this only polls (no allocation).
    pub fn serve(
        &self,
        mut handle: impl FnMut(&ParamRequest, &mut ParamResponse),
    ) -> Result<usize, RuntimeError> {
        let mut n = 0;
        while let Some(active) = self.server.receive().map_err(RuntimeError::receive)? {
            // iceoryx2 0.10 allocates an `Arc` per received request.
            crate::ports::note_loan();
            let mut response = Box::<ParamResponse>::default();
            handle(active.payload(), &mut response);
            // A client that gave up is no error of ours.
            crate::ports::note_loan();
            let _ = active.send_copy(*response);
            n += 1;
        }
        Ok(n)
    }
}

/// Client side (`hexacue ctl`).
#[derive(Debug)]
pub struct ParamClient {
    client: Client<ipc::Service, ParamRequest, (), ParamResponse, ()>,
    prefix: String,
}

impl ParamClient {
    /// A client of the graph's live-parameter service.
    pub fn create(graph: &Graph) -> Result<Self, RuntimeError> {
        let client = open(graph)?
            .client_builder()
            .create()
            .map_err(|e| RuntimeError::setup("create live-parameter client", e))?;
        Ok(ParamClient {
            client,
            prefix: graph.prefix().to_string(),
        })
    }

    /// Send `op` with `text` (cut at [`hexacue_common::wire::PARAM_TEXT_MAX`]
    /// bytes) and wait up to `timeout` for the answer.
    pub fn request(
        &self,
        op: ParamOp,
        text: &str,
        timeout: Duration,
    ) -> Result<Box<ParamResponse>, RuntimeError> {
        let mut req = Box::<ParamRequest>::default();
        req.op = op.code();
        req.len = hexacue_common::wire::put_text(&mut req.text, text);
        let pending = self.client.send_copy(*req).map_err(RuntimeError::send)?;
        let end = monotonic_ns() + timeout.as_nanos() as u64;
        loop {
            if let Some(r) = pending.receive().map_err(RuntimeError::receive)? {
                let mut out = Box::<ParamResponse>::default();
                *out = *r.payload();
                return Ok(out);
            }
            if monotonic_ns() >= end {
                return Err(if pending.number_of_server_connections() == 0 {
                    RuntimeError::NoParamServer {
                        prefix: self.prefix.clone(),
                    }
                } else {
                    RuntimeError::ParamTimeout {
                        timeout_ms: timeout.as_millis() as u64,
                    }
                });
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}
