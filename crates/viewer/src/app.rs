//! The viewer as an egui application: the panels laid out around the figure, the playback
//! clock, and the optional start-up and frame-time measurement.

use crate::figure::{PaintedDisc, figure_ui};
use crate::state::AppState;
use crate::ui::{self, JointSpaceTextures};
use std::time::{Duration, Instant};

/// The viewer: its state, the cached textures, and what the figure painted last.
pub struct ViewerApp {
    /// Everything the viewer shows.
    pub state: AppState,
    /// The joint-space textures.
    pub textures: JointSpaceTextures,
    /// The limited-joint discs of the last frame, far to near.
    pub painted: Vec<PaintedDisc>,
    measure: Option<Measure>,
}

impl ViewerApp {
    /// The application over `state`.
    #[must_use]
    pub fn new(state: AppState) -> Self {
        Self { state, textures: JointSpaceTextures::default(), painted: Vec::new(), measure: None }
    }

    /// Measures start-up (from `start`) and, for `seconds`, the frame times while the selected
    /// joint's sliders sweep as if dragged; prints both to stderr and closes the window.
    #[must_use]
    pub fn with_measure(mut self, start: Instant, seconds: f32) -> Self {
        self.measure = Some(Measure::new(start, seconds));
        self
    }

    /// One frame of the whole viewer into `ui`, painting every background.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        self.frame_ui(ui, false);
    }

    /// One frame; with `cleared`, the window is already cleared to the panel colour (see
    /// [`eframe::App::clear_color`]) and panels paint no background: a full-window fill per
    /// frame is most of the cost of a frame on software OpenGL.
    fn frame_ui(&mut self, ui: &mut egui::Ui, cleared: bool) {
        let dt = ui.input(|i| i.stable_dt);
        if self.state.advance(dt) || self.state.playback.as_ref().is_some_and(|p| p.playing) {
            ui.ctx().request_repaint();
        }
        let panel = egui::Frame::side_top_panel(ui.style());
        let panel = if cleared { panel.fill(egui::Color32::TRANSPARENT) } else { panel };
        egui::Panel::top("top").frame(panel).show(ui, |ui| {
            ui::top_bar(ui, &mut self.state);
            ui::banners(ui, &mut self.state);
        });
        egui::Panel::bottom("playback").frame(panel).resizable(false).show(ui, |ui| {
            ui::playback_bar(ui, &mut self.state);
            if self.state.playback.is_some() {
                ui.allocate_ui(egui::vec2(ui.available_width(), 110.0), |ui| ui::anomalies(ui, &mut self.state));
            }
        });
        egui::Panel::left("joints").frame(panel).resizable(false).exact_size(250.0).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                ui::joint_list(ui, &mut self.state);
                ui.separator();
                ui::joint_sliders(ui, &mut self.state);
                ui.separator();
                ui::random_poses(ui, &mut self.state);
            });
        });
        egui::Panel::right("space").frame(panel).resizable(false).exact_size(236.0).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| ui::joint_space(ui, &mut self.state, &mut self.textures));
        });
        let background = if cleared { egui::Frame::NONE } else { egui::Frame::NONE.fill(ui.visuals().panel_fill) };
        egui::CentralPanel::default().frame(background).show(ui, |ui| {
            self.painted = figure_ui(ui, &mut self.state);
        });
    }
}

impl eframe::App for ViewerApp {
    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        visuals.panel_fill.to_normalized_gamma_f32()
    }

    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let began = Instant::now();
        if let Some(m) = &mut self.measure {
            m.begin_frame(began, frame.info().cpu_usage, &mut self.state);
            ui.ctx().request_repaint();
        }
        self.frame_ui(ui, true);
        if let Some(m) = &mut self.measure
            && m.end_frame(began)
        {
            ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
        }
    }
}

/// Start-up and frame-time measurement (`viewer --measure SECONDS`).
struct Measure {
    start: Instant,
    seconds: f32,
    sweep_start: Option<Instant>,
    last_begin: Option<Instant>,
    /// Per frame: (time since the previous frame began, time in the viewer's ui code).
    frames: Vec<(Duration, Duration)>,
    /// Per frame, eframe's time for the previous frame without the buffer swap: ui, layout,
    /// tessellation and GL calls (a software GL rasterises mostly during the swap).
    eframe: Vec<f64>,
    done: bool,
}

impl Measure {
    fn new(start: Instant, seconds: f32) -> Self {
        Self {
            start,
            seconds,
            sweep_start: None,
            last_begin: None,
            frames: Vec::new(),
            eframe: Vec::new(),
            done: false,
        }
    }

    /// Sweeps the selected joint's sliders through most of their range, changing the twist
    /// every frame so the discriminator slice is rebuilt every frame too (the worst case of a
    /// drag).
    fn begin_frame(&mut self, now: Instant, eframe_seconds: Option<f32>, state: &mut AppState) {
        match self.last_begin {
            None => {}
            Some(prev) if self.sweep_start.is_none() => {
                crate::log(format_args!(
                    "viewer: measure: first frame presented {:.0} ms after start (its ui pass began at {:.0} ms)",
                    ms(now - self.start),
                    ms(prev - self.start)
                ));
                self.sweep_start = Some(now);
            }
            Some(prev) => {
                let t = (now - self.sweep_start.expect("set")).as_secs_f32();
                if let Some(j) = state.selected {
                    let w = std::f32::consts::TAU;
                    state.set_slider(
                        j,
                        [150.0 * (w * t / 3.0).sin(), 90.0 * (w * t / 4.0).cos(), 170.0 * (w * t / 2.0).sin()],
                    );
                }
                self.frames.push((now - prev, Duration::ZERO));
                self.eframe.extend(eframe_seconds.map(|s| f64::from(s) * 1e3));
            }
        }
        self.last_begin = Some(now);
    }

    /// Records the ui time; returns true once, when the sweep is over and reported.
    fn end_frame(&mut self, began: Instant) -> bool {
        if let Some(last) = self.frames.last_mut() {
            last.1 = began.elapsed();
        }
        let over = self.sweep_start.is_some_and(|s| s.elapsed().as_secs_f32() >= self.seconds);
        if !over || self.done {
            return false;
        }
        self.done = true;
        let elapsed = self.sweep_start.expect("over").elapsed().as_secs_f32();
        let mut interval: Vec<f64> = self.frames.iter().map(|f| ms(f.0)).collect();
        let mut work: Vec<f64> = self.frames.iter().map(|f| ms(f.1)).collect();
        crate::log(format_args!(
            "viewer: measure: {} frames in {elapsed:.1} s of slider sweep ({:.1} fps)\n\
             viewer: measure: frame interval {}\n\
             viewer: measure: viewer ui code {}\n\
             viewer: measure: eframe frame without swap {}",
            self.frames.len(),
            self.frames.len() as f32 / elapsed,
            stats(&mut interval),
            stats(&mut work),
            stats(&mut self.eframe)
        ));
        true
    }
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// "median 16.6 ms, p95 17.0 ms, max 21.3 ms".
fn stats(v: &mut [f64]) -> String {
    if v.is_empty() {
        return "no frames".to_owned();
    }
    v.sort_by(f64::total_cmp);
    let q = |f: f64| v[((v.len() - 1) as f64 * f).round() as usize];
    format!("median {:.2} ms, p95 {:.2} ms, max {:.2} ms", q(0.5), q(0.95), v[v.len() - 1])
}
