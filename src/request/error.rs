//! Why a request cannot be read, in neutral words: the service answers it as a
//! problem, the command line prints it.

use crate::planning::validate::FieldError;

/// What kind of fault a [`RequestError`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// Not well-formed JSON, or data after the document (`malformed_json`, 400).
    Malformed,
    /// A well-formed document with a field that is missing, unknown, of the wrong
    /// type or shape, or out of range (`invalid_field`, 422).
    Invalid,
}

/// A request that cannot be read: the field at fault (its JSON path, when there is
/// one), what is wrong with it, and the kind of fault.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RequestError {
    /// The JSON path of the field at fault; none for the document as a whole.
    pub field: Option<String>,
    /// What is wrong, in words for the user.
    pub detail: String,
    /// Malformed or invalid.
    pub kind: ErrorKind,
}

impl RequestError {
    /// A document that is not well-formed JSON.
    pub fn malformed(detail: impl Into<String>) -> RequestError {
        RequestError { field: None, detail: detail.into(), kind: ErrorKind::Malformed }
    }

    /// A well-formed document that does not fit.
    pub fn invalid(detail: impl Into<String>) -> RequestError {
        RequestError { field: None, detail: detail.into(), kind: ErrorKind::Invalid }
    }

    /// Names the field.
    pub fn field(mut self, field: impl Into<String>) -> RequestError {
        self.field = Some(field.into());
        self
    }
}

/// A range or consistency check's error: invalid, naming its field (the detail is
/// the whole `field: reason`, as the service has always answered it).
impl From<FieldError> for RequestError {
    fn from(f: FieldError) -> RequestError {
        RequestError::invalid(f.to_string()).field(f.field)
    }
}

/// `field: detail`, or the detail alone.
impl std::fmt::Display for RequestError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.field {
            Some(field) => write!(f, "{field}: {}", self.detail),
            None => f.write_str(&self.detail),
        }
    }
}

impl std::error::Error for RequestError {}
