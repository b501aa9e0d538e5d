//! A validator for the subset of JSON Schema that the panel plan schemas
//! use (`type`, `properties`, `required`, `additionalProperties: false`,
//! `const`, `enum`, `anyOf`, `items`, `maxItems`, `minimum`, `maximum`;
//! `$schema`, `title` and `description` are annotations). Written from the
//! JSON Schema 2020-12 validation vocabulary, independent of the code that
//! builds the schemas. A keyword outside the subset is an error, never
//! ignored, so a schema that grows a feature this validator does not know
//! fails its tests instead of passing them.
//!
//! ```
//! use panelshield_test_support::schema::validate;
//! use serde_json::json;
//!
//! let s = json!({"type": "object", "required": ["n"], "additionalProperties": false,
//!                "properties": {"n": {"type": "number", "maximum": 3}}});
//! assert!(validate(&s, &json!({"n": 2})).is_ok());
//! assert!(validate(&s, &json!({"n": 4})).is_err());
//! assert!(validate(&s, &json!({"n": 2, "x": 1})).is_err());
//! ```

use serde_json::Value;

/// Whether `instance` is valid under `schema`; the error says where and
/// why not (or which keyword is outside the subset).
pub fn validate(schema: &Value, instance: &Value) -> Result<(), String> {
    check(schema, instance, "$")
}

fn check(schema: &Value, v: &Value, at: &str) -> Result<(), String> {
    let obj = schema
        .as_object()
        .ok_or_else(|| format!("{at}: the schema is not an object"))?;
    for (k, s) in obj {
        match k.as_str() {
            "$schema" | "title" | "description" => {}
            "type" => {
                let t = s
                    .as_str()
                    .ok_or_else(|| format!("{at}: type is not a string"))?;
                let ok = match t {
                    "object" => v.is_object(),
                    "array" => v.is_array(),
                    "string" => v.is_string(),
                    "number" => v.is_number(),
                    "integer" => v.as_f64().is_some_and(|x| x.fract() == 0.0),
                    "boolean" => v.is_boolean(),
                    "null" => v.is_null(),
                    other => return Err(format!("{at}: unknown type {other:?}")),
                };
                if !ok {
                    return Err(format!("{at}: {v} is not of type {t}"));
                }
            }
            "const" => {
                if !same(s, v) {
                    return Err(format!("{at}: {v} is not {s}"));
                }
            }
            "enum" => {
                let all = s
                    .as_array()
                    .ok_or_else(|| format!("{at}: enum is not an array"))?;
                if !all.iter().any(|x| same(x, v)) {
                    return Err(format!("{at}: {v} is not one of {s}"));
                }
            }
            "minimum" | "maximum" => {
                let bound = s
                    .as_f64()
                    .ok_or_else(|| format!("{at}: {k} is not a number"))?;
                if let Some(x) = v.as_f64() {
                    let ok = if k == "minimum" {
                        x >= bound
                    } else {
                        x <= bound
                    };
                    if !ok {
                        return Err(format!("{at}: {x} is outside {k} {bound}"));
                    }
                }
            }
            "required" => {
                let names = s
                    .as_array()
                    .ok_or_else(|| format!("{at}: required is not an array"))?;
                if let Some(o) = v.as_object() {
                    for n in names {
                        let n = n
                            .as_str()
                            .ok_or_else(|| format!("{at}: a required name is not a string"))?;
                        if !o.contains_key(n) {
                            return Err(format!("{at}: required field {n:?} is missing"));
                        }
                    }
                }
            }
            "properties" => {
                let props = s
                    .as_object()
                    .ok_or_else(|| format!("{at}: properties is not an object"))?;
                if let Some(o) = v.as_object() {
                    for (name, value) in o {
                        if let Some(ps) = props.get(name) {
                            check(ps, value, &format!("{at}.{name}"))?;
                        }
                    }
                }
            }
            "additionalProperties" => {
                if s != &Value::Bool(false) {
                    return Err(format!(
                        "{at}: only additionalProperties: false is supported"
                    ));
                }
                if let Some(o) = v.as_object() {
                    let props = obj.get("properties").and_then(Value::as_object);
                    if let Some(extra) = o
                        .keys()
                        .find(|n| !props.is_some_and(|p| p.contains_key(*n)))
                    {
                        return Err(format!("{at}: field {extra:?} is not allowed"));
                    }
                }
            }
            "items" => {
                if let Some(a) = v.as_array() {
                    for (i, x) in a.iter().enumerate() {
                        check(s, x, &format!("{at}[{i}]"))?;
                    }
                }
            }
            "maxItems" => {
                let n = s
                    .as_u64()
                    .ok_or_else(|| format!("{at}: maxItems is not a count"))?;
                if let Some(a) = v.as_array()
                    && a.len() as u64 > n
                {
                    return Err(format!("{at}: {} items, more than {n}", a.len()));
                }
            }
            "anyOf" => {
                let alts = s
                    .as_array()
                    .ok_or_else(|| format!("{at}: anyOf is not an array"))?;
                let mut why = Vec::new();
                for a in alts {
                    match check(a, v, at) {
                        Ok(()) => {
                            why.clear();
                            break;
                        }
                        Err(e) => why.push(e),
                    }
                }
                if !why.is_empty() || alts.is_empty() {
                    return Err(format!("{at}: {v} matches no alternative"));
                }
            }
            other => {
                return Err(format!(
                    "{at}: keyword {other:?} is outside the supported subset"
                ));
            }
        }
    }
    Ok(())
}

/// JSON equality with numbers compared by value (`1` and `1.0` are one
/// number in JSON Schema).
fn same(a: &Value, b: &Value) -> bool {
    match (a.as_f64(), b.as_f64()) {
        (Some(x), Some(y)) if a.is_number() && b.is_number() => x == y,
        _ => a == b,
    }
}
