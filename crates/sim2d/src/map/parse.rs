//! JSON value → [`Map`], by hand rather than through serde's derive so that
//! every error carries the JSON path of the field (`obstacles[1].circle`)
//! and not only a line/column.

use serde_json::Value;

use super::{Map, MovingObstacle, Obstacle, Shape, StartRegion};
use crate::error::{Result, SimError};

struct Ctx<'a> {
    source: &'a str,
}

impl Ctx<'_> {
    fn err(&self, field: &str, reason: impl Into<String>) -> SimError {
        SimError::Map {
            source_name: self.source.to_string(),
            field: field.to_string(),
            reason: reason.into(),
        }
    }

    fn object<'v>(
        &self,
        v: &'v Value,
        path: &str,
        allowed: &[&str],
    ) -> Result<&'v serde_json::Map<String, Value>> {
        let obj = v
            .as_object()
            .ok_or_else(|| self.err(path, format!("expected an object, found {}", kind(v))))?;
        if let Some(k) = obj.keys().find(|k| !allowed.contains(&k.as_str())) {
            return Err(self.err(
                &join(path, k),
                format!("unknown key `{k}`; allowed keys are {allowed:?}"),
            ));
        }
        Ok(obj)
    }

    fn number(&self, v: &Value, path: &str) -> Result<f64> {
        v.as_f64()
            .ok_or_else(|| self.err(path, format!("expected a number, found {}", kind(v))))
    }

    fn array<'v>(&self, v: &'v Value, path: &str) -> Result<&'v Vec<Value>> {
        v.as_array()
            .ok_or_else(|| self.err(path, format!("expected an array, found {}", kind(v))))
    }

    fn numbers<const N: usize>(&self, v: &Value, path: &str, what: &str) -> Result<[f64; N]> {
        let arr = self.array(v, path)?;
        if arr.len() != N {
            return Err(self.err(
                path,
                format!("expected {N} numbers {what}, found {} values", arr.len()),
            ));
        }
        let mut out = [0.0; N];
        for (i, (o, x)) in out.iter_mut().zip(arr).enumerate() {
            *o = self.number(x, &format!("{path}[{i}]"))?;
        }
        Ok(out)
    }

    fn points(&self, v: &Value, path: &str) -> Result<Vec<[f64; 2]>> {
        self.array(v, path)?
            .iter()
            .enumerate()
            .map(|(i, p)| self.numbers::<2>(p, &format!("{path}[{i}]"), "[x, y]"))
            .collect()
    }

    fn required<'v>(
        &self,
        obj: &'v serde_json::Map<String, Value>,
        path: &str,
        key: &str,
    ) -> Result<&'v Value> {
        obj.get(key)
            .ok_or_else(|| self.err(&join(path, key), "missing required field"))
    }

    fn shape(&self, v: &Value, path: &str) -> Result<Shape> {
        let obj = self.object(v, path, &["box", "circle", "polygon"])?;
        if obj.len() != 1 {
            return Err(self.err(
                path,
                format!(
                    "a shape has exactly one of the keys \"box\", \"circle\", \"polygon\"; found {}",
                    obj.len()
                ),
            ));
        }
        let (k, val) = obj
            .iter()
            .next()
            .ok_or_else(|| self.err(path, "empty shape"))?;
        let p = join(path, k);
        Ok(match k.as_str() {
            "box" => Shape::Box(self.numbers::<4>(val, &p, "[xmin, ymin, xmax, ymax]")?),
            "circle" => Shape::Circle(self.numbers::<3>(val, &p, "[cx, cy, r]")?),
            _ => Shape::Polygon(self.points(val, &p)?),
        })
    }
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// Converts a parsed JSON document into a [`Map`] (structure only; the
/// geometry is checked by `validate`).
pub(super) fn map_from_value(v: &Value, source: &str) -> Result<Map> {
    let cx = Ctx { source };
    let top = cx.object(
        v,
        "",
        &["name", "size", "obstacles", "goal", "start", "moving"],
    )?;
    let name = match top.get("name") {
        None => String::new(),
        Some(Value::String(s)) => s.clone(),
        Some(other) => {
            return Err(cx.err("name", format!("expected a string, found {}", kind(other))));
        }
    };
    let size = cx.numbers::<2>(cx.required(top, "", "size")?, "size", "[width, height]")?;
    let goal = cx.numbers::<2>(cx.required(top, "", "goal")?, "goal", "[x, y]")?;

    let start_v = cx.required(top, "", "start")?;
    let st = cx.object(start_v, "start", &["x", "y", "theta"])?;
    let range = |key: &str| -> Result<[f64; 2]> {
        let path = format!("start.{key}");
        cx.numbers::<2>(cx.required(st, "start", key)?, &path, "[lo, hi]")
    };
    let start = StartRegion {
        x: range("x")?,
        y: range("y")?,
        theta: range("theta")?,
    };

    let mut obstacles = Vec::new();
    if let Some(obs) = top.get("obstacles") {
        for (i, o) in cx.array(obs, "obstacles")?.iter().enumerate() {
            obstacles.push(Obstacle {
                shape: cx.shape(o, &format!("obstacles[{i}]"))?,
            });
        }
    }

    let mut moving = Vec::new();
    if let Some(mv) = top.get("moving") {
        for (i, m) in cx.array(mv, "moving")?.iter().enumerate() {
            let path = format!("moving[{i}]");
            let obj = cx.object(m, &path, &["shape", "path", "speed"])?;
            moving.push(MovingObstacle {
                shape: cx.shape(cx.required(obj, &path, "shape")?, &join(&path, "shape"))?,
                path: cx.points(cx.required(obj, &path, "path")?, &join(&path, "path"))?,
                speed: cx.number(cx.required(obj, &path, "speed")?, &join(&path, "speed"))?,
            });
        }
    }

    Ok(Map {
        name,
        size,
        obstacles,
        goal,
        start,
        moving,
    })
}
