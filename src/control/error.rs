//! What can go wrong in the controller: inconsistent inputs and invalid settings.

/// An input the control law cannot use; every variant names the group (and row) at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    #[error("no feature group given to the controller")]
    NoGroups,
    #[error("group `{group}`: {what} has {found} rows, expected {expected}")]
    RowMismatch { group: String, what: &'static str, found: usize, expected: usize },
    #[error("group `{group}`: jacobian has {found} columns, expected {expected} (joints of the first group)")]
    ColumnMismatch { group: String, found: usize, expected: usize },
    #[error("group `{group}`, row {row}: {what} is not finite ({value})")]
    NonFinite { group: String, row: usize, what: &'static str, value: f64 },
    #[error("invalid limits: {0}")]
    Limits(String),
}
