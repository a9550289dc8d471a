//! OutSim telemetry over UDP (Live for Speed; the same layout some other
//! games and tools send) as vehicle motion.
//!
//! A non-blocking UDP socket bound to `input.outsim.bind` (default
//! 127.0.0.1:4123). Each poll drains what arrived (bounded), drops datagrams
//! from senders outside `allowed_sources`, parses each
//! ([`OutSimPacket::parse`]: size, OutSim2 header, NaN/Inf), checks the
//! OutSim ID, converts to ISO 8855 and hands it to the [`TelemetryGuard`],
//! which resamples to the frame and keeps game nonsense off the platform.
//! Nothing that arrives can make the source panic or allocate.

use std::io::ErrorKind;
use std::net::{IpAddr, SocketAddr, UdpSocket};

use hexacue_common::config::input::OutSimConfig;

use super::outsim_packet::OutSimPacket;
use super::telemetry_guard::{GuardConfig, TelemetryGuard};
use super::{
    OutputKind, RejectReason, Source, SourceCounters, SourceFlags, SourceFrame, SourceOutput,
};

/// Datagrams read per poll at most (≈ 2.5 s of a 100 Hz stream): a flood
/// cannot hold the frame up; the rest waits in the socket buffer.
const MAX_DATAGRAMS_PER_POLL: usize = 256;
/// Receive buffer, bytes: larger than any accepted packet, so an oversized
/// datagram is seen as such (the kernel truncates beyond it).
const RECV_BUF_LEN: usize = 2048;

/// Why the OutSim listener could not start.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum OutSimError {
    /// `input.outsim.bind` is not an `IP:port`.
    #[error("input.outsim.bind = \"{0}\" is not an IP:port address (e.g. \"127.0.0.1:4123\")")]
    BadAddress(String),
    /// The socket could not be bound or set up.
    #[error(
        "cannot listen for OutSim on {addr}: {message} (input.outsim.bind; \
         is another program on that port?)"
    )]
    Bind {
        /// The address.
        addr: String,
        /// OS error.
        message: String,
    },
}

/// OutSim over UDP as a [`Source`] of vehicle motion.
#[derive(Debug)]
pub struct OutSimSource {
    socket: UdpSocket,
    allowed: Vec<IpAddr>,
    expected_id: Option<i32>,
    guard: TelemetryGuard,
    counters: SourceCounters,
    last_packet: Option<OutSimPacket>,
    buf: [u8; RECV_BUF_LEN],
}

impl OutSimSource {
    /// Bind the listener of `[input.outsim]` (validated).
    pub fn bind(c: &OutSimConfig) -> Result<Self, OutSimError> {
        let addr: SocketAddr = c
            .bind
            .parse()
            .map_err(|_| OutSimError::BadAddress(c.bind.clone()))?;
        let bind_err = |e: std::io::Error| OutSimError::Bind {
            addr: addr.to_string(),
            message: e.to_string(),
        };
        let socket = UdpSocket::bind(addr).map_err(bind_err)?;
        socket.set_nonblocking(true).map_err(bind_err)?;
        Ok(OutSimSource {
            socket,
            allowed: c.allowed_addrs().iter().map(|a| a.to_canonical()).collect(),
            expected_id: i32::try_from(c.expected_id)
                .ok()
                .filter(|_| c.expected_id >= 0),
            guard: TelemetryGuard::new(GuardConfig::new(c)),
            counters: SourceCounters::default(),
            last_packet: None,
            buf: [0; RECV_BUF_LEN],
        })
    }

    /// The bound address (port 0 in the config picks a free one).
    pub fn local_addr(&self) -> Option<SocketAddr> {
        self.socket.local_addr().ok()
    }

    /// The newest well-formed packet from an allowed sender (raw, in the
    /// game's axes), for a probe.
    pub fn last_packet(&self) -> Option<&OutSimPacket> {
        self.last_packet.as_ref()
    }

    /// Counters so far.
    pub fn counters(&self) -> &SourceCounters {
        &self.counters
    }

    /// Handle one datagram from `from` received at `now_ns`.
    fn handle(&mut self, len: usize, from: SocketAddr, now_ns: u64) {
        let ip = from.ip().to_canonical();
        if !self.allowed.contains(&ip) {
            self.counters.reject(RejectReason::Sender);
            return;
        }
        let packet = match OutSimPacket::parse(&self.buf[..len.min(RECV_BUF_LEN)]) {
            Ok(p) => p,
            Err(r) => {
                self.counters.reject(r);
                return;
            }
        };
        if let Some(id) = self.expected_id {
            if packet.id != Some(id) {
                self.counters.reject(RejectReason::WrongId);
                return;
            }
        }
        self.last_packet = Some(packet);
        self.guard
            .offer(&packet.to_sample(), now_ns, &mut self.counters);
    }
}

impl Source for OutSimSource {
    fn output_kind(&self) -> OutputKind {
        OutputKind::Motion
    }

    fn poll(&mut self, now_ns: u64) -> SourceFrame {
        for _ in 0..MAX_DATAGRAMS_PER_POLL {
            match self.socket.recv_from(&mut self.buf) {
                Ok((len, from)) => self.handle(len, from, now_ns),
                Err(e) if e.kind() == ErrorKind::WouldBlock => break,
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(_) => {
                    self.counters.read_errors += 1;
                    break;
                }
            }
        }
        let (motion, flags) = self.guard.frame(now_ns, &mut self.counters);
        SourceFrame {
            output: SourceOutput::Motion(motion),
            flags: SourceFlags(flags),
            counters: self.counters,
        }
    }
}
