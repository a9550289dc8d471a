//! The runtime's error types. iceoryx2's own error enums are kept typed in
//! [`IoxError`] (small `Copy` enums; match on them), never turned into
//! strings.

use iceoryx2::node::{NodeCreationFailure, NodeListFailure};
use iceoryx2::port::client::RequestSendError;
use iceoryx2::port::listener::{ListenerCreateError, ListenerWaitError};
use iceoryx2::port::notifier::NotifierCreateError;
use iceoryx2::port::publisher::PublisherCreateError;
use iceoryx2::port::reader::{EntryHandleError, ReaderCreateError};
use iceoryx2::port::subscriber::SubscriberCreateError;
use iceoryx2::port::writer::{EntryHandleMutError, WriterCreateError};
use iceoryx2::port::{LoanError, ReceiveError, SendError};
use iceoryx2::prelude::SemanticStringError;
use iceoryx2::service::builder::blackboard::{BlackboardCreateError, BlackboardOpenError};
use iceoryx2::service::builder::event::EventOpenOrCreateError;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError;
use iceoryx2::service::builder::request_response::RequestResponseOpenOrCreateError;
use iceoryx2::service::port_factory::client::ClientCreateError;
use iceoryx2::service::port_factory::server::ServerCreateError;
use iceoryx2::service::service_name::ServiceNameError;
use iceoryx2::service::ServiceListError;
use iceoryx2_cal::named_concept::NamedConceptRemoveError;

/// An error reported by iceoryx2, by the call that reported it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum IoxError {
    /// Creating a node.
    #[error("{0}")]
    NodeCreation(#[from] NodeCreationFailure),
    /// Listing the nodes of a graph.
    #[error("{0}")]
    NodeList(#[from] NodeListFailure),
    /// A node, service or file name that iceoryx2 does not accept.
    #[error("{0:?}")]
    Name(#[from] SemanticStringError),
    /// A service name that iceoryx2 does not accept.
    #[error("{0}")]
    ServiceName(#[from] ServiceNameError),
    /// Opening or creating a publish-subscribe service.
    #[error("{0}")]
    PublishSubscribe(#[from] PublishSubscribeOpenOrCreateError),
    /// Opening or creating an event service.
    #[error("{0}")]
    Event(#[from] EventOpenOrCreateError),
    /// Opening or creating a request-response service.
    #[error("{0}")]
    RequestResponse(#[from] RequestResponseOpenOrCreateError),
    /// Creating a publisher.
    #[error("{0}")]
    Publisher(#[from] PublisherCreateError),
    /// Creating a subscriber.
    #[error("{0}")]
    Subscriber(#[from] SubscriberCreateError),
    /// Creating a notifier.
    #[error("{0}")]
    Notifier(#[from] NotifierCreateError),
    /// Creating a listener.
    #[error("{0}")]
    Listener(#[from] ListenerCreateError),
    /// Creating a request-response server.
    #[error("{0}")]
    Server(#[from] ServerCreateError),
    /// Creating a request-response client.
    #[error("{0}")]
    Client(#[from] ClientCreateError),
    /// Loaning a sample.
    #[error("{0}")]
    Loan(#[from] LoanError),
    /// Sending a sample.
    #[error("{0}")]
    Send(#[from] SendError),
    /// Receiving a sample.
    #[error("{0}")]
    Receive(#[from] ReceiveError),
    /// Waiting on a listener (other than an interrupted wait, which the
    /// ports retry).
    #[error("{0}")]
    Wait(#[from] ListenerWaitError),
    /// Sending a request.
    #[error("{0}")]
    RequestSend(#[from] RequestSendError),
    /// Creating a blackboard.
    #[error("{0}")]
    BlackboardCreate(#[from] BlackboardCreateError),
    /// Opening a blackboard.
    #[error("{0}")]
    BlackboardOpen(#[from] BlackboardOpenError),
    /// Creating a blackboard writer.
    #[error("{0}")]
    Writer(#[from] WriterCreateError),
    /// Creating a blackboard reader.
    #[error("{0}")]
    Reader(#[from] ReaderCreateError),
    /// Getting a blackboard entry to read.
    #[error("{0}")]
    Entry(#[from] EntryHandleError),
    /// Getting a blackboard entry to write.
    #[error("{0}")]
    EntryMut(#[from] EntryHandleMutError),
    /// Listing the services of a graph.
    #[error("{0}")]
    ServiceList(#[from] ServiceListError),
    /// Removing a graph's management segment.
    #[error("{0}")]
    Remove(#[from] NamedConceptRemoveError),
}

/// What went wrong setting up or running a graph port.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RuntimeError {
    /// The graph prefix is not usable as an iceoryx2 file-name prefix.
    #[error("invalid graph prefix `{prefix}`: {allowed}")]
    BadPrefix {
        /// The prefix as given.
        prefix: String,
        /// What is allowed.
        allowed: &'static str,
    },
    /// A node, service or port could not be created or opened.
    #[error("cannot {what}: {source}")]
    Setup {
        /// What was being set up (e.g. "open service hexacue/leg_command").
        what: String,
        /// iceoryx2's reason.
        source: IoxError,
    },
    /// Loaning or sending a sample failed.
    #[error("send failed: {0}")]
    Send(IoxError),
    /// Receiving a sample or waiting for an event failed.
    #[error("receive failed: {0}")]
    Receive(IoxError),
    /// No process serves the graph's control service.
    #[error("no supervisor serves the control service of graph `{prefix}` (is its kinematics process running with this prefix?)")]
    NoControlServer {
        /// The graph prefix.
        prefix: String,
    },
    /// The control service did not answer in time.
    #[error("the supervisor did not answer within {timeout_ms} ms")]
    ControlTimeout {
        /// How long was waited, ms.
        timeout_ms: u64,
    },
    /// An injected fault (SIGUSR1) asked the process to fail.
    #[error("injected fault: the process was asked to fail (SIGUSR1)")]
    InjectedExit,
    /// No process serves the washout's live-parameter service.
    #[error("no washout serves the live-parameter service of graph `{prefix}` (is its washout process running with this prefix?)")]
    NoParamServer {
        /// The graph prefix.
        prefix: String,
    },
    /// The live-parameter service did not answer in time.
    #[error("the washout did not answer within {timeout_ms} ms")]
    ParamTimeout {
        /// How long was waited, ms.
        timeout_ms: u64,
    },
    /// A system call failed.
    #[error("{what}: {errno}")]
    Os {
        /// The call.
        what: &'static str,
        /// The errno.
        errno: nix::errno::Errno,
    },
}

impl RuntimeError {
    /// A [`RuntimeError::Setup`] from an iceoryx2 error.
    pub fn setup(what: impl Into<String>, source: impl Into<IoxError>) -> Self {
        let e = RuntimeError::Setup {
            what: what.into(),
            source: source.into(),
        };
        tracing::debug!(error = %e, "runtime setup failed");
        e
    }

    /// A [`RuntimeError::Send`] from an iceoryx2 error.
    pub fn send(source: impl Into<IoxError>) -> Self {
        RuntimeError::Send(source.into())
    }

    /// A [`RuntimeError::Receive`] from an iceoryx2 error.
    pub fn receive(source: impl Into<IoxError>) -> Self {
        RuntimeError::Receive(source.into())
    }

    /// A [`RuntimeError::Os`] from an errno.
    pub fn os(what: &'static str, errno: nix::errno::Errno) -> Self {
        RuntimeError::Os { what, errno }
    }

    /// True for errors the user must fix (a bad prefix): exit status 2.
    pub fn is_usage(&self) -> bool {
        matches!(self, RuntimeError::BadPrefix { .. })
    }
}
