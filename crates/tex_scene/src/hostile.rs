//! Helpers for the hostile-input tests of scene files (here and in `tests/objects.rs`):
//! every leaf of a JSON value by its path, and the place a path names, so a test can put
//! a hostile value at each leaf in turn.

use serde_json::{json, Value};

/// The values every hostile test puts at every leaf: zero, negative, huge, tiny, the
/// integer limits, fractions where integers go, and every JSON type where a number goes.
pub fn values() -> Vec<Value> {
    vec![
        json!(0),
        json!(-1),
        json!(1e308),
        json!(-1e308),
        json!(1e-308),
        json!(u64::MAX),
        json!(4294967296u64),
        json!(0.5),
        json!(65),
        json!("x"),
        json!(null),
        json!([]),
        json!({}),
        json!(true),
    ]
}

/// The path (object keys as strings, array indices as numbers) of every leaf of `v`.
pub fn leaves(v: &Value) -> Vec<Vec<Value>> {
    fn walk(v: &Value, path: &mut Vec<Value>, out: &mut Vec<Vec<Value>>) {
        match v {
            Value::Object(m) => {
                for (k, x) in m {
                    path.push(Value::from(k.as_str()));
                    walk(x, path, out);
                    path.pop();
                }
            }
            Value::Array(a) => {
                for (k, x) in a.iter().enumerate() {
                    path.push(Value::from(k));
                    walk(x, path, out);
                    path.pop();
                }
            }
            _ => out.push(path.clone()),
        }
    }
    let mut out = Vec::new();
    walk(v, &mut Vec::new(), &mut out);
    out
}

/// The value at `path` (from [`leaves`]) inside `v`.
pub fn at<'a>(v: &'a mut Value, path: &[Value]) -> &'a mut Value {
    path.iter().fold(v, |v, k| match k {
        Value::String(s) => &mut v[s.as_str()],
        Value::Number(n) => &mut v[n.as_u64().unwrap_or(u64::MAX) as usize],
        _ => v,
    })
}
