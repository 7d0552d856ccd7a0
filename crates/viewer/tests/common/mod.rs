//! Fixtures the tests make for themselves (no shared data, no shipped assets needed): limits
//! for the 14 Human3.6M joints and small exp-map files.
// Each test binary uses a part of these helpers.
#![allow(dead_code)]

use egui_kittest::Harness;
use joint_limits::shipped::LimitsArg;
use joint_limits::{
    Activation, Discriminator, DiscriminatorWeights, Grid, JointModel, JointSpec, LookupMapBuilder, Metrics,
    Provenance, Skeleton, SwingTwist,
};
use std::path::{Path, PathBuf};
use viewer::{AppState, StartOptions, ViewerApp};

/// Writes limits for every limited Human3.6M joint into `dir`: valid swings are those within
/// 40° of zero (1° bins), valid twists `[−30°, 30°]`, the densest bin at zero swing (so the
/// typical pose is the rest pose). With `network`, each model also has a
/// one-unit discriminator that calls a rotation valid iff `s1 < 54°` (logit
/// `10·tanh(3 − 10·s1/π)`), so the two judges disagree for `s1` below −40°.
pub fn write_limits(dir: &Path, network: bool) {
    let skeleton = Skeleton::h36m();
    let mut b = LookupMapBuilder::new(Grid::PAPER);
    for i in -40..=40 {
        for k in -40..=40 {
            if i * i + k * k <= 40 * 40 {
                for tau in [-30.0, 30.0] {
                    b.add(SwingTwist::from_degrees(i as f32 + 0.5, k as f32 + 0.5, tau));
                }
            }
        }
    }
    for _ in 0..10 {
        b.add(SwingTwist::from_degrees(0.5, 0.5, 0.0));
    }
    let map = b.build();
    for j in skeleton.limited_joints() {
        let name = skeleton.joints()[j].name.clone();
        let provenance = Provenance { dataset: "test fixture".into(), ..Provenance::default() };
        let spec = JointSpec::from_skeleton(&skeleton, j).expect("a limited joint");
        let mut model = JointModel::from_map(spec, map.clone(), provenance.clone());
        if network {
            let d = Discriminator::new(DiscriminatorWeights {
                activation: Activation::Tanh,
                w1: vec![-10.0, 0.0, 0.0],
                b1: vec![3.0],
                w2: vec![10.0],
                b2: 0.0,
            })
            .expect("valid weights");
            model = model.with_discriminator(d, Metrics::default(), provenance);
        }
        model.save(dir.join(format!("{name}.jlim"))).expect("write fixture");
    }
}

/// Writes an exp-map file of `frames` frames (99 columns): every rotation zero, except the
/// exp maps given per frame as `(frame, joint, r)`.
pub fn write_expmap(path: &Path, frames: usize, set: &[(usize, &str, [f32; 3])]) {
    let skeleton = Skeleton::h36m();
    let mut text = String::new();
    for f in 0..frames {
        let mut row = vec![0.0f32; 99];
        for &(ff, joint, r) in set {
            if ff == f {
                let j = skeleton.index_of(joint).expect("joint");
                row[3 + 3 * j..6 + 3 * j].copy_from_slice(&r);
            }
        }
        let fields: Vec<String> = row.iter().map(|v| format!("{v}")).collect();
        text.push_str(&fields.join(","));
        text.push('\n');
    }
    std::fs::write(path, text).expect("write motion");
}

/// A temporary folder with fixture limits in `paper/`.
pub struct Fixture {
    pub dir: tempfile::TempDir,
}

impl Fixture {
    pub fn new(network: bool) -> Self {
        let dir = tempfile::tempdir().expect("tempdir");
        write_limits(&dir.path().join("paper"), network);
        Self { dir }
    }

    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    /// Start options with the limits of `paper/`.
    pub fn options(&self) -> StartOptions {
        StartOptions { limits: Some(LimitsArg::Folder(self.path("paper"))), ..StartOptions::default() }
    }
}

/// A harness running the whole viewer in a 1280×800 window.
pub fn harness(options: &StartOptions) -> Harness<'static, ViewerApp> {
    let app = ViewerApp::new(AppState::new(options));
    let mut h = Harness::builder().with_size([1280.0, 800.0]).build_ui_state(|ui, app: &mut ViewerApp| app.ui(ui), app);
    h.run();
    h
}

/// The fill colours of the circles painted at `pos` (within 1 point), from the frame's shapes.
pub fn circle_fills_at(h: &Harness<'_, ViewerApp>, pos: egui::Pos2) -> Vec<egui::Color32> {
    h.output()
        .shapes
        .iter()
        .filter_map(|s| match &s.shape {
            egui::Shape::Circle(c) if c.center.distance(pos) < 1.0 => Some(c.fill),
            _ => None,
        })
        .collect()
}

/// The painted disc of `joint`: its position and the fill the figure reported.
pub fn disc(h: &Harness<'_, ViewerApp>, joint: &str) -> (egui::Pos2, egui::Color32) {
    let j = h.state().state.skeleton.index_of(joint).expect("joint");
    let d = h.state().painted.iter().find(|d| d.joint == j).expect("disc painted");
    (d.pos, d.color)
}
