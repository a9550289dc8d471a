//! What is recorded: every frame topic of the graph, the washout's tuning,
//! live-parameter changes, graph events and every process's status; and how
//! a sample becomes one JSON message (`seq`, `origin_time_ns`,
//! `publish_time_ns` of its [`FrameHeader`], then the payload's fields, SI
//! units in the names as in `common/core/src/wire.rs`).

use hexacue_common::wire::{
    EventKind, FrameHeader, GraphEvent, ParamChange, ParamOp, ProcessState, ProcessStatus,
    StageKind, SupervisorFault, SupervisorState,
};
use serde::Serialize;
use serde_json::{json, Map, Value};

/// Message encoding of every channel.
pub const MESSAGE_ENCODING: &str = "json";
/// Schema encoding of every channel.
pub const SCHEMA_ENCODING: &str = "jsonschema";

/// Channel topic of a process's status: `status/<name>`, as its service.
pub fn status_topic(name: &str) -> String {
    hexacue_common::wire::status_service(name)
}

/// The header fields, then the payload's (a payload that does not
/// serialize to an object is put under `value`).
pub fn frame_json<T: Serialize>(h: &FrameHeader, payload: &T) -> Value {
    let mut m = Map::new();
    m.insert("seq".into(), json!(h.seq));
    m.insert("origin_time_ns".into(), json!(h.origin_time_ns));
    m.insert("publish_time_ns".into(), json!(h.publish_time_ns));
    match serde_json::to_value(payload) {
        Ok(Value::Object(fields)) => m.extend(fields),
        Ok(v) => {
            m.insert("value".into(), v);
        }
        Err(e) => {
            m.insert("error".into(), json!(e.to_string()));
        }
    }
    Value::Object(m)
}

/// A status sample, with the codes also spelled out (`stage_name`,
/// `state_name`, `supervisor_state_name`, `fault_name`) for people reading
/// it in Foxglove or PlotJuggler.
pub fn status_json(h: &FrameHeader, s: &ProcessStatus) -> Value {
    let mut v = frame_json(h, s);
    if let Value::Object(m) = &mut v {
        let name = |o: Option<&'static str>| json!(o.unwrap_or("?"));
        m.insert(
            "stage_name".into(),
            name(StageKind::from_code(s.stage).map(|k| k.name())),
        );
        m.insert(
            "state_name".into(),
            name(ProcessState::from_code(s.state).map(|k| k.name())),
        );
        m.insert(
            "supervisor_state_name".into(),
            name(SupervisorState::from_code(s.supervisor_state).map(|k| k.name())),
        );
        m.insert(
            "fault_name".into(),
            name(SupervisorFault::from_code(s.fault).map(|k| k.name())),
        );
    }
    v
}

/// A live-parameter change: generation, the last frame before it, the
/// request (`set` lines or a preset's TOML).
pub fn param_change_json(h: &FrameHeader, c: &ParamChange) -> Value {
    json!({
        "seq": h.seq,
        "origin_time_ns": h.origin_time_ns,
        "publish_time_ns": h.publish_time_ns,
        "generation": c.generation,
        "last_seq": c.last_seq,
        "op": ParamOp::from_code(c.op).map_or("?", |o| o.name()),
        "text": hexacue_common::wire::get_text(&c.text, c.len),
    })
}

/// A graph event: its kind and text.
pub fn event_json(h: &FrameHeader, e: &GraphEvent) -> Value {
    json!({
        "seq": h.seq,
        "origin_time_ns": h.origin_time_ns,
        "publish_time_ns": h.publish_time_ns,
        "kind": EventKind::from_code(e.kind).map_or("?", |k| k.name()),
        "text": e.text(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use hexacue_common::wire::DriverInput;

    #[test]
    fn a_frame_message_has_the_header_then_the_payload() {
        let h = FrameHeader {
            seq: 7,
            origin_time_ns: 10,
            publish_time_ns: 12,
        };
        let v = frame_json(
            &h,
            &DriverInput {
                steer_rad: 0.1,
                pedal_torque_nm: 2.0,
                brake: 0.0,
            },
        );
        assert_eq!(v["seq"], 7);
        assert_eq!(v["publish_time_ns"], 12);
        assert_eq!(v["steer_rad"], 0.1);
        let e = event_json(
            &h,
            &GraphEvent::new(EventKind::Inject, "drop servo feedback"),
        );
        assert_eq!(e["kind"], "inject");
        assert_eq!(e["text"], "drop servo feedback");
    }
}
