//! The panels of the viewer, as small functions of the [`AppState`]: the top bar (limits,
//! judge, resets), the error banner, the joint list and sliders, random poses, the joint-space
//! pictures and the playback bar with its list of anomalous frames.

use crate::figure::verdict_line;
use crate::joint_space::{SwingView, occupancy_image, slice_image};
use crate::judge::{JointState, judge_label};
use crate::state::{AppState, MAX_SLIDER_DEG, Sampler};
use egui::{Color32, Rect, RichText, Sense, Stroke, TextureHandle, TextureOptions, Ui, Vec2};
use joint_limits::Judge;
use joint_limits::shipped::LimitsArg;
use std::f32::consts::PI;
use std::path::PathBuf;

/// The labels of the three sliders of the selected joint (the test suite finds them by these).
pub const SLIDER_LABELS: [&str; 3] = ["s1", "s2", "τ"];

/// The top bar: limits folder, judge, view and pose resets.
pub fn top_bar(ui: &mut Ui, state: &mut AppState) {
    ui.horizontal_wrapped(|ui| {
        ui.strong("joint-limits");
        ui.separator();
        limits_picker(ui, state);
        ui.separator();
        ui.label("Judge:");
        for &judge in Judge::ALL {
            ui.radio_value(&mut state.judge, judge, judge_label(judge));
        }
        let nets = state.has_discriminators();
        ui.add_enabled_ui(nets, |ui| ui.checkbox(&mut state.disagreement, "Where they disagree"))
            .inner
            .on_hover_text("Amber where the look-up map and the discriminator disagree")
            .on_disabled_hover_text(if !state.binding.is_bound() {
                "The limits in use judge none of this skeleton's joints."
            } else {
                "The limits in use hold no discriminator to compare with the map."
            });
        ui.separator();
        if ui.button("Reset view").clicked() {
            state.camera = state.home_camera();
        }
        if ui.button("Reset pose").clicked() {
            state.reset_pose();
        }
        ui.label("Help").on_hover_text(
            "Drag the figure to orbit, scroll to zoom, click a joint disc to select it, hover it for its verdict.\n\
             Green: valid, red: invalid, amber: map and network disagree, grey: no model.\n\
             Click or drag on the occupancy map to set the swing.",
        );
    });
}

/// The short name of a set of limits in the picker.
#[must_use]
pub fn choice_name(arg: &LimitsArg) -> String {
    match arg {
        LimitsArg::Shipped(set) | LimitsArg::Method(set) => set.name().to_owned(),
        LimitsArg::Folder(dir) => {
            dir.file_name().map_or_else(|| dir.display().to_string(), |n| n.to_string_lossy().into_owned())
        }
    }
}

fn limits_picker(ui: &mut Ui, state: &mut AppState) {
    let current = state.limits.as_ref().map(|(a, _)| a.clone());
    let mut chosen: Option<LimitsArg> = None;
    let text = current.as_ref().map_or_else(|| "none".to_owned(), choice_name);
    egui::ComboBox::from_label("limits").selected_text(text).show_ui(ui, |ui| {
        for arg in &state.choices {
            let hover = match arg {
                LimitsArg::Shipped(set) | LimitsArg::Method(set) => set.terms().to_owned(),
                LimitsArg::Folder(dir) => dir.display().to_string(),
            };
            if ui.selectable_label(current.as_ref() == Some(arg), choice_name(arg)).on_hover_text(hover).clicked() {
                chosen = Some(arg.clone());
            }
        }
    });
    if let Some(arg) = chosen {
        state.load_limits(arg);
    }
}

/// Errors (red) and notes (amber), each until dismissed.
pub fn banners(ui: &mut Ui, state: &mut AppState) {
    banner(ui, &mut state.errors, Color32::from_rgb(90, 20, 20));
    banner(ui, &mut state.notes, Color32::from_rgb(95, 70, 10));
}

/// One banner of `fill` per message, with a button that dismisses it.
fn banner(ui: &mut Ui, messages: &mut Vec<String>, fill: Color32) {
    let mut dismissed = None;
    for (i, e) in messages.iter().enumerate() {
        egui::Frame::new().fill(fill).inner_margin(6.0).corner_radius(4.0).show(ui, |ui| {
            ui.horizontal(|ui| {
                if ui.small_button("Dismiss").clicked() {
                    dismissed = Some(i);
                }
                ui.add(egui::Label::new(RichText::new(e).color(Color32::WHITE)).wrap());
            });
        });
    }
    if let Some(i) = dismissed {
        messages.remove(i);
    }
}

/// The limited joints with their states; clicking one selects it.
pub fn joint_list(ui: &mut Ui, state: &mut AppState) {
    ui.heading("Joints");
    let verdicts = state.verdicts();
    egui::Grid::new("joint-list").num_columns(2).spacing([6.0, 2.0]).show(ui, |ui| {
        for &j in &state.binding.joints.clone() {
            let v = verdicts[j];
            let js = state.state_of(v.as_ref());
            ui.horizontal(|ui| {
                let (rect, _) = ui.allocate_exact_size(Vec2::splat(12.0), Sense::hover());
                ui.painter().circle(rect.center(), 5.5, js.color(), Stroke::new(1.0, Color32::BLACK));
                let name = &state.skeleton.joints()[j].name;
                if ui.selectable_label(state.selected == Some(j), name).clicked() {
                    state.selected = Some(j);
                }
            });
            ui.label(match v.and_then(|v| v.probability) {
                Some(p) => format!("p = {p:.2}"),
                None => js.word().to_owned(),
            });
            ui.end_row();
        }
    });
    limits_notes(ui, state);
}

fn limits_notes(ui: &mut Ui, state: &AppState) {
    let b = &state.binding;
    if let Some((to, apart)) = b.rest_pose() {
        ui.small(format!(
            "The limits {} were learned on the {to} skeleton, whose joints this one rests otherwise ({}): each pose is converted to the {to} rest pose before it is judged, and the sliders turn each joint in the {to} skeleton's joint frame.",
            state.limits_label(),
            apart.summary()
        ));
    }
    if b.is_bound() && !state.has_discriminators() {
        ui.small("These limits hold no discriminator yet: the look-up map (Eq. 6) judges.");
    }
    if b.is_bound() && !b.missing.is_empty() {
        let judged = b.joints.len() - b.missing.len();
        ui.small(format!("{judged} of {} joints have a model; none for: {}", b.joints.len(), b.missing.join(", ")));
    }
    if !b.unbound.is_empty() {
        ui.colored_label(
            Color32::from_rgb(230, 180, 60),
            format!(
                "Not judged: the limits {} were learned on another skeleton ({} of their joints differ):",
                state.limits_label(),
                b.unbound.len()
            ),
        );
        for line in &b.unbound {
            ui.small(line);
        }
        if let Some(e) = &b.unconverted {
            ui.small(format!("Nor through its rest pose: {e}"));
        }
    }
}

/// The selected joint's sliders, verdict and reset buttons.
pub fn joint_sliders(ui: &mut Ui, state: &mut AppState) {
    let Some(j) = state.selected.filter(|j| state.binding.joints.contains(j)) else {
        ui.label(if state.binding.joints.is_empty() {
            "No joint to judge: this skeleton has no three-axis joint with a bone to twist about, and the limits in use fit none."
        } else {
            "Select a joint in the list or on the figure."
        });
        return;
    };
    ui.heading(format!("Selected: {}", state.skeleton.joints()[j].name));
    ui.small("Swing (s1, s2) and twist τ, degrees, in the joint frame (twist about the bone).");
    let mut deg = state.sliders[j];
    let mut changed = false;
    for (value, label) in deg.iter_mut().zip(SLIDER_LABELS) {
        let range = -MAX_SLIDER_DEG..=MAX_SLIDER_DEG;
        let slider = egui::Slider::new(value, range).text(label).suffix("°").fixed_decimals(1);
        changed |= ui.add(slider).changed();
    }
    // A slider rounds its value to the 0.1° it shows and reports that as a change: only a move
    // beyond the rounding is the user's (else a projected or played rotation would be snapped
    // to the 0.1° grid, which may lie outside the limits).
    if changed && deg.iter().zip(state.sliders[j]).any(|(a, b)| (a - b).abs() > 0.051) {
        state.pause();
        state.set_slider(j, deg);
    }
    let v = state.verdicts()[j].filter(|v| v.st.is_some());
    match v {
        Some(v) => {
            let js = state.state_of(Some(&v));
            let name = &state.skeleton.joints()[j].name;
            ui.label(RichText::new(format!("{name}: {}", js.word())).color(js.color()).strong().size(16.0));
            ui.label(verdict_line(&v));
            let [s1, s2, tau] = v.st.map_or([0.0; 3], joint_limits::SwingTwist::to_degrees);
            // ±180° are one angle: a twist of 180° read back as −180° is not a long swing.
            let wrap = |x: f32| (x + 180.0).rem_euclid(360.0) - 180.0;
            let d = [wrap(s1 - deg[0]), wrap(s2 - deg[1]), wrap(tau - deg[2])];
            if d.iter().any(|x| x.abs() > 0.05) {
                ui.small(format!(
                    "The sliders' swing passes 180°: as a rotation this is (s1, s2, τ) = ({s1:.1}°, {s2:.1}°, {tau:.1}°)."
                ));
            }
        }
        None => {
            ui.label(RichText::new("no model").color(JointState::Unjudged.color()));
        }
    }
    // Wrapped: the three buttons are wider than the side panel.
    ui.horizontal_wrapped(|ui| {
        if ui.button("Reset joint").clicked() {
            state.reset_joint(j);
        }
        if ui.button("Random joint").on_hover_text("A random rotation of this joint").clicked() {
            state.randomize(Some(j));
        }
        if ui
            .button("Project to valid")
            .on_hover_text("Move this joint to the nearest rotation the judge accepts")
            .clicked()
        {
            state.project_joint(j);
        }
    });
    projection_summary(ui, state, false);
}

/// What the last projection of a joint (or, with `pose`, of the pose) did.
fn projection_summary(ui: &mut Ui, state: &AppState, pose: bool) {
    if let Some(p) = state.projection.as_ref().filter(|p| p.pose == pose) {
        ui.small(&p.text);
    }
}

/// Random poses (Fig. 8): the sampler and the buttons.
pub fn random_poses(ui: &mut Ui, state: &mut AppState) {
    ui.heading("Random poses");
    egui::ComboBox::from_label("sampler").selected_text(state.sampler.label()).show_ui(ui, |ui| {
        for s in [Sampler::NearLimit, Sampler::UniformSo3] {
            ui.selectable_value(&mut state.sampler, s, s.label());
        }
    });
    ui.horizontal(|ui| {
        if ui.button("Random pose").on_hover_text("A random rotation of every limited joint").clicked() {
            state.randomize(None);
        }
        if ui
            .button("Project pose to valid")
            .on_hover_text("Move every limited joint to the nearest rotation the judge accepts")
            .clicked()
        {
            state.project_pose();
        }
    });
    projection_summary(ui, state, true);
    if let Some(s) = &state.random_summary {
        ui.small(s);
    }
}

/// Textures of the joint-space pictures, rebuilt only when what they show changes.
#[derive(Default)]
pub struct JointSpaceTextures {
    occupancy: Option<((u64, usize), TextureHandle, SwingView)>,
    slice: Option<((u64, usize, u32, u32), TextureHandle)>,
    /// Whether the pictures show all of `[−180°, 180°]²` rather than the data's extent.
    pub full_range: bool,
    /// How many times the slice was computed (the test suite checks it is cached).
    pub slice_builds: u64,
}

/// Side of the joint-space pictures, points.
const PICTURE: f32 = 220.0;

/// The selected joint's space: occupancy with the current swing, the twist interval at that
/// swing with the current twist, and the discriminator slice at the current twist.
pub fn joint_space(ui: &mut Ui, state: &mut AppState, textures: &mut JointSpaceTextures) {
    ui.heading("Joint space");
    let Some(j) = state.selected else { return };
    let Some(model) = state.binding.model(j) else {
        ui.label("No model for this joint.");
        return;
    };
    let Some(v) = state.verdicts()[j] else { return };
    let Some(st) = v.st else { return };
    ui.checkbox(&mut textures.full_range, "Full ±180° (else zoomed to the data)");
    let key = (state.generation, j);
    if textures.occupancy.as_ref().is_none_or(|(k, ..)| *k != key) {
        let tex = ui.ctx().load_texture("occupancy", occupancy_image(model.map()), TextureOptions::NEAREST);
        textures.occupancy = Some((key, tex, SwingView::fit(model.map())));
    }
    let (_, occupancy, fitted) = textures.occupancy.as_ref().expect("built above");
    let (occupancy, view) = (occupancy.id(), if textures.full_range { SwingView::FULL } else { *fitted });
    let slice_key = (state.generation, j, st.tau.to_bits(), view.half.to_bits());
    if textures.slice.as_ref().is_none_or(|(k, _)| *k != slice_key) {
        let tex = ui.ctx().load_texture("slice", slice_image(model, st.tau, view), TextureOptions::LINEAR);
        textures.slice = Some((slice_key, tex));
        textures.slice_builds += 1;
    }
    let slice = textures.slice.as_ref().map(|(_, t)| t.id()).expect("built above");
    let bins = model.map().occupied_bins();
    let has_net = model.discriminator().is_some();
    let twist = model.map().twist_intervals(st.s1, st.s2).to_vec();
    let colour = state.state_of(Some(&v)).color();

    ui.label(format!("Swing occupancy (Eq. 4): {bins} bins"));
    let response = swing_picture(ui, occupancy, view.uv(), view, st, colour);
    if let Some(pos) = response.interact_pointer_pos().filter(|_| response.dragged() || response.clicked()) {
        let (s1, s2) = view.to_swing(pos, response.rect);
        let q = state.binding.local_of(&state.skeleton, j, joint_limits::SwingTwist::new(s1, s2, st.tau));
        state.pause();
        state.set_local(j, q);
    }
    twist_bar(ui, &twist, st.tau);
    let [_, _, tau] = st.to_degrees();
    ui.label(if has_net {
        format!("Discriminator p(valid) at τ = {tau:.1}°")
    } else {
        format!("Eq. (6) at τ = {tau:.1}° (no discriminator)")
    });
    let full_uv = Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
    swing_picture(ui, slice, full_uv, view, st, colour);
}

/// A swing picture of `view` with circles at 90° and 180° of swing and the current swing
/// marked.
fn swing_picture(
    ui: &mut Ui,
    texture: egui::TextureId,
    uv: Rect,
    view: SwingView,
    st: joint_limits::SwingTwist,
    colour: Color32,
) -> egui::Response {
    let (rect, response) = ui.allocate_exact_size(Vec2::splat(PICTURE), Sense::click_and_drag());
    let painter = ui.painter_at(rect);
    painter.image(texture, rect, uv, Color32::WHITE);
    let centre = view.to_pos(0.0, 0.0, rect);
    let grey = Stroke::new(1.0, Color32::from_gray(110));
    for swing in [PI / 2.0, PI] {
        painter.circle_stroke(centre, 0.5 * rect.width() * swing / view.half, grey);
    }
    painter.line_segment([rect.center_top(), rect.center_bottom()], Stroke::new(0.5, Color32::from_gray(80)));
    painter.line_segment([rect.left_center(), rect.right_center()], Stroke::new(0.5, Color32::from_gray(80)));
    // A swing outside the view is marked at the edge, in its direction.
    let p = view.to_pos(st.s1, st.s2, rect).clamp(rect.min, rect.max);
    painter.circle(p, 5.0, colour, Stroke::new(2.0, Color32::WHITE));
    let font = egui::FontId::monospace(10.0);
    let half = view.half.to_degrees();
    painter.text(
        rect.right_bottom() - Vec2::new(3.0, 3.0),
        egui::Align2::RIGHT_BOTTOM,
        format!("s1 → {half:.0}°"),
        font.clone(),
        Color32::GRAY,
    );
    painter.text(
        rect.left_top() + Vec2::new(3.0, 3.0),
        egui::Align2::LEFT_TOP,
        format!("↑ s2 {half:.0}°"),
        font,
        Color32::GRAY,
    );
    response.on_hover_text("s1 right, s2 up; circles at 90° and 180° of swing")
}

/// The twist axis `[−180°, 180°]` with the intervals allowed at the current swing (Eq. 5,
/// smoothed, for the paper's map) and the current twist.
fn twist_bar(ui: &mut Ui, twist: &[[f32; 2]], tau: f32) {
    let (rect, _) = ui.allocate_exact_size(Vec2::new(PICTURE, 18.0), Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, Color32::from_gray(40));
    let x = |t: f32| rect.left() + (t + PI) / (2.0 * PI) * rect.width();
    for &[lo, hi] in twist {
        let band = Rect::from_x_y_ranges(x(lo)..=x(hi).max(x(lo) + 1.0), rect.y_range());
        painter.rect_filled(band, 2.0, Color32::from_rgb(40, 140, 70));
    }
    let inside = twist.iter().any(|&[lo, hi]| tau >= lo && tau <= hi);
    let marker = if inside { crate::judge::VALID } else { crate::judge::INVALID };
    painter.line_segment([egui::pos2(x(tau), rect.top()), egui::pos2(x(tau), rect.bottom())], Stroke::new(3.0, marker));
    let text: Vec<String> =
        twist.iter().map(|[lo, hi]| format!("[{:.1}°, {:.1}°]", lo.to_degrees(), hi.to_degrees())).collect();
    ui.small(if text.is_empty() {
        "Unoccupied swing: no twist is allowed here".to_owned()
    } else {
        format!("Allowed twist here (Eq. 5): {}", text.join(", "))
    });
}

/// The motion path field and, with a motion loaded, the transport and the scrub bar.
pub fn playback_bar(ui: &mut Ui, state: &mut AppState) {
    ui.horizontal(|ui| {
        let label = ui.label("Motion:");
        let field = egui::TextEdit::singleline(&mut state.motion_path)
            .hint_text("H36M or CMU exp map (.txt, .csv), BVH, AMC (ASF beside it), or gzipped")
            .desired_width(540.0);
        let enter = ui.add(field).labelled_by(label.id).lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
        if ui.button("Open").clicked() || enter {
            let path = PathBuf::from(state.motion_path.trim());
            state.open_motion(&path);
        }
        if state.playback.is_some() && ui.button("Close").clicked() {
            state.close_motion();
        }
    });
    let (judge, disagreement) = (state.judge, state.disagreement);
    let Some(p) = &mut state.playback else { return };
    let (n, rate) = (p.len(), p.motion.frame_rate);
    let mut seek = None;
    let mut step = 0;
    ui.horizontal(|ui| {
        if ui.button("Prev").on_hover_text("Previous frame (Left arrow)").clicked() {
            step = -1;
        }
        // Playing what cannot move would only repaint, every frame, for ever.
        // The reason is written only when it is shown, not in every frame.
        let why = |ui: &mut Ui| {
            ui.label(if n < 2 {
                "A motion of one frame does not play".to_owned()
            } else {
                format!(
                    "The file's frame rate, {} fps, is not a finite positive number: the motion does not play",
                    two_digits(rate)
                )
            });
        };
        let play = egui::Button::new(if p.playing { "Pause" } else { "Play" });
        let play = ui.add_enabled(p.can_play(), play).on_hover_text("Play or pause (Space)").on_disabled_hover_ui(why);
        if play.clicked() {
            p.playing = !p.playing;
        }
        if ui.button("Next").on_hover_text("Next frame (Right arrow)").clicked() {
            step = 1;
        }
        let mut f = p.frame;
        ui.spacing_mut().slider_width = 360.0;
        let scrub = egui::Slider::new(&mut f, 0..=n - 1).text("frame");
        if ui.add(scrub).changed() {
            seek = Some(f);
        }
        ui.label(format!("{:.2} s of {:.2} s at {} fps", p.time(), n as f32 / rate, two_digits(rate)));
        let flagged = p.anomalies(judge, disagreement).flagged_frames();
        ui.label(format!("{flagged} of {} flagged", joint_limits::counted(n, "frame")));
    });
    // The keys, while no widget has the keyboard: a focused slider takes the arrows, a text
    // field every key, and a focused button Space.
    if ui.memory(|m| m.focused().is_none()) {
        use egui::Key;
        let (space, left, right) =
            ui.input(|i| (i.key_pressed(Key::Space), i.key_pressed(Key::ArrowLeft), i.key_pressed(Key::ArrowRight)));
        if space && p.can_play() {
            p.playing = !p.playing;
        }
        step += isize::from(right) - isize::from(left);
    }
    if step != 0 {
        state.step(step);
    }
    if let Some(f) = seek {
        state.seek(f);
    }
}

/// A frame rate `x` with the decimals that show two significant digits, none from 10 up: 120,
/// 30, 2.5, 0.28; a rate that is not finite and positive as it is.
fn two_digits(x: f32) -> String {
    if !(x.is_finite() && x > 0.0) {
        return x.to_string();
    }
    let decimals = |v: f64| (1.0 - v.log10().floor()).clamp(0.0, 9.0) as usize;
    let d = decimals(f64::from(x));
    // Rounding may carry into the next digit (9.96 → 10.0): the decimals of the rounded value.
    let rounded: f64 = format!("{x:.d$}").parse().unwrap_or(f64::from(x));
    let d = d.min(decimals(rounded));
    format!("{x:.d$}")
}

/// Runs of frames with flagged joints; clicking one jumps to its first frame and selects its
/// first flagged joint.
pub fn anomalies(ui: &mut Ui, state: &mut AppState) {
    let what = if state.disagreement { "where map and network disagree" } else { "with invalid joints" };
    let (judge, disagreement) = (state.judge, state.disagreement);
    let Some(p) = &mut state.playback else { return };
    let frame = p.frame;
    let a = p.anomalies(judge, disagreement);
    ui.label(format!("Frames {what}: {}", joint_limits::counted(a.runs.len(), "run")));
    let mut jump = None;
    let row = ui.text_style_height(&egui::TextStyle::Button) + 4.0;
    egui::ScrollArea::vertical().id_salt("anomalies").auto_shrink([false, false]).show_rows(
        ui,
        row,
        a.runs.len(),
        |ui, range| {
            for k in range {
                let run = &a.runs[k];
                if ui.selectable_label((run.start..=run.end).contains(&frame), &a.labels[k]).clicked() {
                    jump = Some(run.start);
                }
            }
        },
    );
    if let Some(f) = jump {
        state.pause();
        state.go_to_flagged(f);
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn frame_rates_are_shown_to_two_significant_digits() {
        let rates = [120.0, 50.0, 29.97, 9.96, 2.5, 1.0 / 3.3, 0.0999, 1.0 / 3600.0, 1e6];
        let shown: Vec<String> = rates.map(super::two_digits).to_vec();
        assert_eq!(shown, ["120", "50", "30", "10", "2.5", "0.30", "0.10", "0.00028", "1000000"]);
        // A rate no file gives, but a motion built by hand may hold.
        let odd: Vec<String> = [0.0, -50.0, f32::NAN, f32::INFINITY].map(super::two_digits).to_vec();
        assert_eq!(odd, ["0", "-50", "NaN", "inf"]);
    }
}
