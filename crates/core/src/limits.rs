//! Per-joint learned limits as shipped in model files: a look-up map, optionally a trained
//! discriminator, and where they came from.

use crate::discriminator::Discriminator;
use crate::lookup_map::LookupMap;
use crate::model_file::{self, ModelFileError};
use crate::swing_twist::{Composition, JointFrame, SwingTwist};
use glam::Quat;
use std::path::Path;

/// Which method built the limits.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum LimitsMode {
    /// The paper's exact method: 1° bins, inf/sup twist, masked 3×3 smoothing (§4.1).
    #[default]
    Paper,
    /// Limits that generalise to unseen people (see the `train eval` documentation).
    Robust,
}

impl LimitsMode {
    /// The name used on the command line and as the asset folder.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Robust => "robust",
        }
    }
}

/// Where a model came from: enough to rebuild it.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Provenance {
    /// Data set name, e.g. "Human3.6M exp maps".
    pub dataset: String,
    /// Subjects or files the model was learned from.
    pub subjects: Vec<String>,
    /// The command that made it.
    pub command: String,
    /// Version of the crate that made it.
    pub version: String,
    /// Seed of the random parts, if any.
    pub seed: Option<u64>,
}

/// Test-split figures of a trained discriminator (percentages 0–100 of the test set).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Metrics {
    /// Hidden units of the chosen network.
    pub hidden: usize,
    /// Accuracy, %.
    pub accuracy: f32,
    /// Invalid samples judged valid, % of the test set.
    pub false_positive: f32,
    /// Valid samples judged invalid, % of the test set.
    pub false_negative: f32,
}

/// Everything learned for one joint.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JointModel {
    /// Joint name in its skeleton.
    pub joint: String,
    /// The frame whose +y is the joint's twist axis.
    pub frame: JointFrame,
    /// The swing-twist composition the map and network were learned in.
    pub composition: Composition,
    /// The method that built the map.
    pub mode: LimitsMode,
    /// The look-up map (Eqs. 3–6).
    pub map: LookupMap,
    /// The trained discriminator, if any.
    pub discriminator: Option<Discriminator>,
    /// Its test figures.
    pub metrics: Option<Metrics>,
    /// Where it came from.
    pub provenance: Provenance,
}

impl JointModel {
    /// Reads a model file.
    ///
    /// # Errors
    /// [`ModelFileError`] if the file cannot be read or decoded.
    pub fn load(path: &Path) -> Result<Self, ModelFileError> {
        model_file::load(path)
    }

    /// Writes a model file atomically.
    ///
    /// # Errors
    /// [`ModelFileError`] if the file cannot be written.
    pub fn save(&self, path: &Path) -> Result<(), ModelFileError> {
        model_file::save(path, self)
    }

    /// The swing-twist maps of a joint-local rotation in this joint's frame, or `None` for a
    /// non-finite or zero quaternion.
    #[must_use]
    pub fn swing_twist(&self, local: Quat) -> Option<SwingTwist> {
        SwingTwist::from_quat_in_frame(local, self.frame, self.composition).ok()
    }
}
