//! Typed access to golden JSON values with errors that name the file and field.

use serde_json::Value;

use crate::error::{Result, SimError};

/// A JSON value plus the file and key path it came from, for error messages.
pub struct Field<'a> {
    /// The golden file's path, as given to the check.
    pub file: &'a str,
    /// Key path from the root (`a.b[3]`; empty at the root).
    pub path: String,
    /// The value at `path`.
    pub value: &'a Value,
}

impl<'a> Field<'a> {
    fn err(&self, reason: impl Into<String>) -> SimError {
        SimError::GoldenField {
            path: self.file.to_string(),
            field: self.path.clone(),
            reason: reason.into(),
        }
    }

    /// A nested field by `.`-separated key path.
    pub fn get(&self, key: &str) -> Result<Field<'a>> {
        let mut v = self.value;
        for k in key.split('.') {
            v = v
                .get(k)
                .ok_or_else(|| self.err(format!("missing key `{key}`")))?;
        }
        Ok(Field {
            file: self.file,
            path: if self.path.is_empty() {
                key.to_string()
            } else {
                format!("{}.{}", self.path, key)
            },
            value: v,
        })
    }

    /// Whether a nested key exists.
    pub fn has(&self, key: &str) -> bool {
        self.get(key).is_ok()
    }

    /// The value as a number.
    pub fn as_f64(&self) -> Result<f64> {
        self.value.as_f64().ok_or_else(|| self.err("not a number"))
    }

    /// The value as a number, cast to `f32`.
    pub fn as_f32(&self) -> Result<f32> {
        Ok(self.as_f64()? as f32)
    }

    /// The value as an integer.
    pub fn as_i64(&self) -> Result<i64> {
        self.value
            .as_i64()
            .ok_or_else(|| self.err("not an integer"))
    }

    /// The value as a non-negative integer.
    pub fn as_usize(&self) -> Result<usize> {
        let v = self.as_i64()?;
        usize::try_from(v).map_err(|_| self.err(format!("negative size {v}")))
    }

    /// The value as a boolean (`true`/`false` or the integers 0/1).
    pub fn as_bool(&self) -> Result<bool> {
        match self.value {
            Value::Bool(b) => Ok(*b),
            // 0/1 integers are accepted as booleans.
            Value::Number(n) if n.as_i64() == Some(0) || n.as_i64() == Some(1) => {
                Ok(n.as_i64() == Some(1))
            }
            _ => Err(self.err("not a boolean")),
        }
    }

    /// The value as a string.
    pub fn as_str(&self) -> Result<&'a str> {
        self.value.as_str().ok_or_else(|| self.err("not a string"))
    }

    /// The value as an array.
    pub fn as_array(&self) -> Result<&'a Vec<Value>> {
        self.value
            .as_array()
            .ok_or_else(|| self.err("not an array"))
    }

    /// Element `i` of an array.
    pub fn at(&self, i: usize) -> Result<Field<'a>> {
        let arr = self.as_array()?;
        let v = arr
            .get(i)
            .ok_or_else(|| self.err(format!("index {i} out of {}", arr.len())))?;
        Ok(Field {
            file: self.file,
            path: format!("{}[{i}]", self.path),
            value: v,
        })
    }

    fn flat<T>(&self, shape: &[usize], conv: &impl Fn(&Field<'a>) -> Result<T>) -> Result<Vec<T>> {
        let arr = self.as_array()?;
        let Some((&n, rest)) = shape.split_first() else {
            return Err(self.err("empty shape"));
        };
        if arr.len() != n {
            return Err(self.err(format!("expected {n} entries, got {}", arr.len())));
        }
        let mut out = Vec::with_capacity(shape.iter().product());
        for i in 0..n {
            let f = self.at(i)?;
            if rest.is_empty() {
                out.push(conv(&f)?);
            } else {
                out.extend(f.flat(rest, conv)?);
            }
        }
        Ok(out)
    }

    /// A float array of `shape`, flattened row-major.
    pub fn f32s(&self, shape: &[usize]) -> Result<Vec<f32>> {
        self.flat(shape, &|f| f.as_f32())
    }

    /// A float array of `shape` in float64 (for labels computed in double).
    pub fn f64s(&self, shape: &[usize]) -> Result<Vec<f64>> {
        self.flat(shape, &|f| f.as_f64())
    }

    /// An integer array of `shape`, flattened row-major.
    pub fn i64s(&self, shape: &[usize]) -> Result<Vec<i64>> {
        self.flat(shape, &|f| f.as_i64())
    }

    /// A boolean array of `shape` (booleans or 0/1), flattened row-major.
    pub fn bools(&self, shape: &[usize]) -> Result<Vec<bool>> {
        self.flat(shape, &|f| f.as_bool())
    }

    /// Length of an array field.
    pub fn array_len(&self) -> Result<usize> {
        Ok(self.as_array()?.len())
    }
}

/// The root field of a parsed file.
pub fn root<'a>(file: &'a str, value: &'a Value) -> Field<'a> {
    Field {
        file,
        path: String::new(),
        value,
    }
}
