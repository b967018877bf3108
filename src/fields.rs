//! Field-level validation errors: what every input check reports (a situation against
//! its scenario, a geographic origin, a request's options), each error naming the field
//! by its JSON path (`situation.uavs[1]`, `origin.lat_deg`) and saying what is wrong.
//!
//! One type for all of them, so that the simulator, the CLI and the HTTP service report
//! problems alike, and a check can collect every problem at once instead of stopping at
//! the first. It is also the wire form of a field error (`Problem.errors` in the API).

use std::fmt;

use serde::{Deserialize, Serialize};

/// One invalid field.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct FieldError {
    /// JSON path of the field, e.g. `situation.uavs[1]`.
    #[schema(example = "situation.uavs[0]")]
    pub field: String,
    /// What is wrong with it.
    #[schema(example = "starts 28.28 km from sams[0], inside its 40 km range at t = 0")]
    pub message: String,
}

impl FieldError {
    /// An error of `field`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> FieldError {
        FieldError {
            field: field.into(),
            message: message.into(),
        }
    }
}

/// Every problem a check found, in the order found. Empty means valid.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct FieldErrors(Vec<FieldError>);

impl FieldErrors {
    /// No errors yet.
    pub fn new() -> FieldErrors {
        FieldErrors(Vec::new())
    }

    /// Records that `field` is invalid.
    pub fn push(&mut self, field: impl Into<String>, message: impl Into<String>) {
        self.0.push(FieldError::new(field, message));
    }

    /// Adds every error of `other`.
    pub fn extend(&mut self, other: FieldErrors) {
        self.0.extend(other.0);
    }

    /// The same errors with every field put under `prefix`: `uavs[0]` under `situation`
    /// becomes `situation.uavs[0]`.
    pub fn under(self, prefix: &str) -> FieldErrors {
        FieldErrors(
            self.0
                .into_iter()
                .map(|e| FieldError {
                    field: format!("{prefix}.{}", e.field),
                    message: e.message,
                })
                .collect(),
        )
    }

    /// Whether no field is invalid.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// How many fields are invalid.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// The errors.
    pub fn iter(&self) -> std::slice::Iter<'_, FieldError> {
        self.0.iter()
    }

    /// The errors, owned.
    pub fn into_vec(self) -> Vec<FieldError> {
        self.0
    }

    /// `Ok(value)` when there are no errors, else the errors.
    pub fn or_ok<T>(self, value: T) -> Result<T, FieldErrors> {
        if self.is_empty() {
            Ok(value)
        } else {
            Err(self)
        }
    }
}

impl From<FieldError> for FieldErrors {
    fn from(e: FieldError) -> Self {
        FieldErrors(vec![e])
    }
}

impl IntoIterator for FieldErrors {
    type Item = FieldError;
    type IntoIter = std::vec::IntoIter<FieldError>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.into_iter()
    }
}

impl FromIterator<FieldError> for FieldErrors {
    fn from_iter<I: IntoIterator<Item = FieldError>>(iter: I) -> Self {
        FieldErrors(iter.into_iter().collect())
    }
}

impl<'a> IntoIterator for &'a FieldErrors {
    type Item = &'a FieldError;
    type IntoIter = std::slice::Iter<'a, FieldError>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.iter()
    }
}

impl fmt::Display for FieldErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (k, e) in self.0.iter().enumerate() {
            if k > 0 {
                f.write_str("; ")?;
            }
            write!(f, "{}: {}", e.field, e.message)?;
        }
        Ok(())
    }
}

impl std::error::Error for FieldErrors {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_nest_under_a_prefix_and_print_in_order() {
        let mut e = FieldErrors::new();
        e.push("uavs[0]", "outside the map");
        e.push("sams", "needs 1 SAM");
        let e = e.under("situation");
        assert_eq!(e.len(), 2);
        assert_eq!(
            e.to_string(),
            "situation.uavs[0]: outside the map; situation.sams: needs 1 SAM"
        );
        assert!(FieldErrors::new().or_ok(1).is_ok());
        assert!(e.or_ok(1).is_err());
    }
}
