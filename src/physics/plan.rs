//! Parameter-only quantities derived once at initialization.
use serde::{Deserialize, Serialize};

/// Derived quantities (placeholder while the physics is written).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {}
