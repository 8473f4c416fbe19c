//! Library error type. Every user-facing failure names what is wrong and what to do.
use thiserror::Error;

#[derive(Debug, Error)]
pub enum GritError {
    /// A case file that cannot be read or parsed.
    #[error("{path}: {message}")]
    CaseFile { path: String, message: String },
    /// A value that breaks a documented rule: `key = value: rule`.
    #[error("{key} = {value}: {rule}")]
    InvalidValue {
        key: String,
        value: String,
        rule: String,
    },
    /// A stage hit its max-steps guard before its end criterion.
    #[error("stage '{stage}' reached its max_steps guard ({steps} steps) before its end criterion: {detail}. Raise stages[{index}].max_steps or relax the criterion")]
    StageGuard {
        stage: String,
        index: usize,
        steps: u64,
        detail: String,
    },
    /// A watchdog found the run unstable.
    #[error("run unstable in stage '{stage}' at step {step}: {sign}. Likely cause: {cause}. Change: {fix}")]
    Unstable {
        stage: String,
        step: u64,
        sign: String,
        cause: String,
        fix: String,
    },
    /// An external solver failed or is missing.
    #[error("{backend}: {message}")]
    Backend { backend: String, message: String },
    #[error("{context}: {source}")]
    Io {
        context: String,
        #[source]
        source: std::io::Error,
    },
}

pub type Result<T> = std::result::Result<T, GritError>;

impl GritError {
    pub fn invalid(
        key: impl Into<String>,
        value: impl std::fmt::Display,
        rule: impl Into<String>,
    ) -> Self {
        GritError::InvalidValue {
            key: key.into(),
            value: value.to_string(),
            rule: rule.into(),
        }
    }
    pub fn io(context: impl Into<String>, source: std::io::Error) -> Self {
        GritError::Io {
            context: context.into(),
            source,
        }
    }
}

/// A backend's state as bytes for a checkpoint (`who`: the backend, for the message).
pub fn encode_state<T: serde::Serialize>(who: &str, state: &T) -> Result<Vec<u8>> {
    bincode::serialize(state).map_err(|e| GritError::Backend {
        backend: who.into(),
        message: format!("cannot serialise the state for a checkpoint: {e}"),
    })
}

/// The state [`encode_state`] wrote.
pub fn decode_state<T: serde::de::DeserializeOwned>(who: &str, bytes: &[u8]) -> Result<T> {
    bincode::deserialize(bytes).map_err(|e| GritError::Backend {
        backend: who.into(),
        message: format!("the checkpoint's state does not read back: {e}"),
    })
}
