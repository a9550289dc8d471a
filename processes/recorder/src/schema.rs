//! JSON schemas of the recorded messages, derived from a serialized value
//! (numbers, integers, arrays of fixed length, nested objects, strings), so
//! a schema cannot drift from the type it describes.

use serde_json::{json, Map, Value};

/// The JSON schema (draft 2020-12) of values shaped like `example`, titled
/// `title`.
pub fn schema_of(title: &str, example: &Value) -> Value {
    let mut s = of(example);
    if let Value::Object(m) = &mut s {
        m.insert(
            "$schema".into(),
            json!("https://json-schema.org/draft/2020-12/schema"),
        );
        m.insert("title".into(), json!(title));
    }
    s
}

fn of(v: &Value) -> Value {
    match v {
        Value::Null => json!({"type": "null"}),
        Value::Bool(_) => json!({"type": "boolean"}),
        Value::Number(n) if n.is_u64() || n.is_i64() => json!({"type": "integer"}),
        Value::Number(_) => json!({"type": "number"}),
        Value::String(_) => json!({"type": "string"}),
        Value::Array(items) => {
            let item = items.first().map(of).unwrap_or_else(|| json!({}));
            json!({"type": "array", "items": item, "minItems": items.len(), "maxItems": items.len()})
        }
        Value::Object(fields) => {
            let mut props = Map::new();
            for (k, v) in fields {
                props.insert(k.clone(), of(v));
            }
            let required: Vec<Value> = fields.keys().map(|k| json!(k)).collect();
            json!({"type": "object", "properties": props, "required": required})
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_schema_names_every_field_with_its_type() {
        let s = schema_of("T", &json!({"seq": 3, "x": [1.5, 2.0], "name": "a"}));
        assert_eq!(s["title"], "T");
        assert_eq!(s["properties"]["seq"]["type"], "integer");
        assert_eq!(s["properties"]["x"]["type"], "array");
        assert_eq!(s["properties"]["x"]["items"]["type"], "number");
        assert_eq!(s["properties"]["x"]["minItems"], 2);
        assert_eq!(s["properties"]["name"]["type"], "string");
    }
}
