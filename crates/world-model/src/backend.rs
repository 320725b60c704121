//! The burn backend the attention model trains and runs on.

use burn::tensor::Device;
use serde::{Deserialize, Serialize};

/// Which of burn's CPU backends runs the attention model (`model.backend`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BackendKind {
    /// burn's Flex backend: the default, faster than NdArray on the optimizer step and quicker
    /// to build (see `cargo xtask bench mead`).
    #[default]
    Flex,
    /// burn's NdArray backend (deprecated upstream), in builds with the `ndarray` feature only
    /// (`cargo build --features ndarray`).
    Ndarray,
}

impl BackendKind {
    /// Whether this build has the backend (NdArray needs the `ndarray` cargo feature).
    pub fn is_built(self) -> bool {
        match self {
            Self::Flex => true,
            Self::Ndarray => cfg!(feature = "ndarray"),
        }
    }

    /// The backend's device, without autodiff. A backend this build lacks (which
    /// [`AttentionConfig::validate`](crate::AttentionConfig::validate) refuses) gives Flex's.
    pub fn device(self) -> Device {
        match self {
            Self::Flex => Device::flex(),
            Self::Ndarray => ndarray_device(),
        }
    }

    /// The name in configs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Flex => "flex",
            Self::Ndarray => "ndarray",
        }
    }
}

#[cfg(feature = "ndarray")]
#[allow(deprecated)] // the design names burn-ndarray; it is opt-in for that reason alone
fn ndarray_device() -> Device {
    Device::ndarray()
}

#[cfg(not(feature = "ndarray"))]
fn ndarray_device() -> Device {
    Device::flex()
}
