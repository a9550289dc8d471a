//! The graph's memory: what must outlive a process of the graph, kept in an
//! iceoryx2 blackboard that the launcher creates, holds and writes for the
//! whole run (`<prefix>/memory`). Today one entry: the servo emulator's last
//! physical state ([`ServoMemory`]), which the launcher copies from the
//! servo feedback it watches, so a restarted emulator resumes from where the
//! platform stood (its legs did not move while the drives were down).
//!
//! The launcher writes, the processes only read: a writer that dies keeps
//! its blackboard entry claimed (iceoryx2 0.10 does not release it on
//! dead-node cleanup), so the one writer is the process that outlives the
//! others.
//!
//! Without a launcher (a process started by hand) there is no memory: a
//! servo then starts at the park pose, as always.

use hexacue_common::wire::ServoMemory;
use iceoryx2::port::writer::{EntryHandleMut, Writer};
use iceoryx2::prelude::*;

use crate::error::RuntimeError;
use crate::graph::Graph;

/// Service-name suffix of the graph's memory.
pub const MEMORY_SERVICE: &str = "memory";
/// Key of the servo's entry.
const SERVO_KEY: u64 = 1;

type Factory = iceoryx2::service::port_factory::blackboard::PortFactory<ipc::Service, u64>;

/// The memory, as its owner (the launcher) holds and writes it.
pub struct GraphMemory {
    servo: EntryHandleMut<ipc::Service, u64, ServoMemory>,
    _writer: Writer<ipc::Service, u64>,
    _service: Factory,
}

impl core::fmt::Debug for GraphMemory {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("GraphMemory")
    }
}

impl GraphMemory {
    /// Create the graph's memory, every entry empty.
    pub fn create(graph: &Graph) -> Result<GraphMemory, RuntimeError> {
        let name = graph.service_name(MEMORY_SERVICE)?;
        let service = graph
            .node()
            .service_builder(&name)
            .blackboard_creator::<u64>()
            .max_readers(8)
            .max_nodes(16)
            .add::<ServoMemory>(SERVO_KEY, ServoMemory::default())
            .create()
            .map_err(|e| RuntimeError::setup(format!("create blackboard {name}"), e))?;
        let writer = service
            .writer_builder()
            .create()
            .map_err(|e| RuntimeError::setup("create the writer of the graph's memory", e))?;
        let servo = writer
            .entry::<ServoMemory>(&SERVO_KEY)
            .map_err(|e| RuntimeError::setup("write the servo's memory", e))?;
        Ok(GraphMemory {
            servo,
            _writer: writer,
            _service: service,
        })
    }

    /// Store the servo's state (a copy into shared memory).
    pub fn store_servo(&self, m: ServoMemory) {
        self.servo.update_with_copy(m);
    }
}

/// What the graph remembers of the servo: `None` when the graph has no
/// memory (no launcher); else the stored state (`valid == 0` before any).
pub fn read_servo(graph: &Graph) -> Result<Option<ServoMemory>, RuntimeError> {
    use iceoryx2::service::builder::blackboard::BlackboardOpenError;
    let name = graph.service_name(MEMORY_SERVICE)?;
    let service = match graph
        .node()
        .service_builder(&name)
        .blackboard_opener::<u64>()
        .open()
    {
        Ok(s) => s,
        Err(BlackboardOpenError::DoesNotExist) => return Ok(None),
        Err(e) => return Err(RuntimeError::setup(format!("open blackboard {name}"), e)),
    };
    let reader = service
        .reader_builder()
        .create()
        .map_err(|e| RuntimeError::setup("create a reader of the graph's memory", e))?;
    let entry = reader
        .entry::<ServoMemory>(&SERVO_KEY)
        .map_err(|e| RuntimeError::setup("read the servo's memory", e))?;
    let v = *entry.get();
    Ok(Some(v))
}
