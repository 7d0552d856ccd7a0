//! PNG pictures of look-up maps in the manner of the paper's figures.
//!
//! - [`swing_occupancy`] (Fig. 2): the occupied swing bins over `(s1, s2)` in degrees, coloured
//!   by the smoothed `tau_min`, `tau_max` and the interval width `tau_max − tau_min`.
//! - [`synthetic_samples`] (Fig. 4): the paper's 25 % valid / 75 % invalid synthetic samples in
//!   the `(s1, s2, tau)` cube, valid green and invalid red, beside `(s1, s2)` slices of
//!   `isValid` (Eq. 6) at three twists.
//!
//! Drawn with plotters into an RGB buffer and encoded with the `png` crate: pure Rust, no
//! system libraries; text uses the Ubuntu Light face embedded by `epaint_default_fonts`.
//! Each function returns the PNG's bytes, which callers write into the set of the models they
//! show ([`joint_limits::SetWriter`]) or into a folder of pictures ([`write_pictures`]).

use anyhow::{Context, Result, bail};
#[cfg(doc)]
use joint_limits::SetWriter;
use joint_limits::sampling::{SampledSets, Sampling, rng};
use joint_limits::{JointModel, LookupMap, SwingTwist, shown, shown_path};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf32;
use plotters::prelude::*;
use rayon::prelude::*;
use std::path::Path;
use std::sync::Once;

/// The font family every picture uses.
pub(crate) const FONT: &str = "sans-serif";

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT)
            .unwrap_or_else(|_| panic!("the embedded Ubuntu Light font is a valid font"));
    });
}

/// Viridis, sampled at nine points, for a value in `[0, 1]`.
fn viridis(t: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 45, 123),
        (59, 82, 139),
        (44, 114, 142),
        (33, 145, 140),
        (40, 174, 128),
        (94, 201, 98),
        (173, 220, 48),
        (253, 231, 37),
    ];
    let x = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let (i, f) = ((x.floor() as usize).min(STOPS.len() - 2), x - x.floor().min((STOPS.len() - 2) as f64));
    let lerp = |a: u8, b: u8| (f64::from(a) + (f64::from(b) - f64::from(a)) * f).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

/// The square `(s1, s2)` window in degrees that shows every valid bin of all `maps` with a
/// margin, rounded out to multiples of 10° and kept inside `[−180°, 180°]`.
fn swing_window(maps: &[&LookupMap]) -> (f32, f32, f32, f32) {
    let (mut lo1, mut hi1, mut lo2, mut hi2) = (f32::MAX, f32::MIN, f32::MAX, f32::MIN);
    for map in maps {
        let grid = map.grid();
        for (b, _) in map.valid_bins() {
            let (i1, i2) = grid.axes_of(b);
            let (c1, c2) = grid.corner_deg(i1, i2);
            let (w1, w2) = grid.size_deg(i1, i2);
            (lo1, hi1, lo2, hi2) = (lo1.min(c1), hi1.max(c1 + w1), lo2.min(c2), hi2.max(c2 + w2));
        }
    }
    if lo1 > hi1 {
        return (-180.0, 180.0, -180.0, 180.0);
    }
    let half = ((hi1 - lo1).max(hi2 - lo2) / 2.0 + 10.0).min(180.0);
    let centre = |lo: f32, hi: f32| ((lo + hi) / 2.0).clamp(-180.0 + half, 180.0 - half);
    let (m1, m2) = (centre(lo1, hi1), centre(lo2, hi2));
    let r = |v: f32, up: bool| {
        if up { ((v / 10.0).ceil() * 10.0).min(180.0) } else { ((v / 10.0).floor() * 10.0).max(-180.0) }
    };
    (r(m1 - half, false), r(m1 + half, true), r(m2 - half, false), r(m2 + half, true))
}

/// The span `[lowest, highest]` of a bin's twist intervals and the twist they cover, radians.
fn bin_twists(intervals: &[[f32; 2]]) -> ([f32; 2], f32) {
    let lo = intervals.iter().map(|i| i[0]).fold(f32::INFINITY, f32::min);
    let hi = intervals.iter().map(|i| i[1]).fold(f32::NEG_INFINITY, f32::max);
    ([lo, hi], intervals.iter().map(|i| i[1] - i[0]).sum())
}

/// Bin `b`'s rectangle in `(s1, s2)` degrees.
fn bin_rect(map: &LookupMap, b: usize) -> [(f32, f32); 2] {
    let grid = map.grid();
    let (i1, i2) = grid.axes_of(b);
    let (c1, c2) = grid.corner_deg(i1, i2);
    let (w1, w2) = grid.size_deg(i1, i2);
    [(c1, c2), (c1 + w1, c2 + w2)]
}

/// A chart of the swing plane over `window` (degrees: s1 across, s2 up) with its axes drawn,
/// light grid lines if `grid`.
pub(crate) fn swing_chart<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, Shift>,
    caption: &str,
    (caption_size, margin): (u32, u32),
    (x0, x1, y0, y1): (f32, f32, f32, f32),
    grid: bool,
) -> Result<ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf32, RangedCoordf32>>> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, caption_size))
        .margin(margin)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let mut mesh = chart.configure_mesh();
    mesh.x_desc("s1 (°)")
        .y_desc("s2 (°)")
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16));
    if grid {
        mesh.bold_line_style(RGBColor(225, 225, 225)).light_line_style(TRANSPARENT);
    } else {
        mesh.disable_mesh();
    }
    mesh.draw()?;
    Ok(chart)
}

/// One coloured swing map: a value per bin that allows a twist (degrees), on a colour bar
/// from `vmin` to `vmax` degrees. `value` gets the bin's twist span and covered twist.
fn draw_bins_panel(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    map: &LookupMap,
    window: (f32, f32, f32, f32),
    title: &str,
    (vmin, vmax): (f32, f32),
    value: impl Fn([f32; 2], f32) -> f32,
) -> Result<()> {
    let values: Vec<(usize, f32)> = map
        .valid_bins()
        .map(|(b, iv)| {
            let (span, covered) = bin_twists(iv);
            (b, value(span, covered).to_degrees())
        })
        .collect();
    let span = (vmax - vmin).max(1e-3);
    let (plot, bar) = area.split_horizontally(area.dim_in_pixel().0 - 90);
    let mut chart = swing_chart(&plot, title, (20, 8), window, true)?;
    chart.draw_series(
        values.iter().map(|&(b, v)| Rectangle::new(bin_rect(map, b), viridis(f64::from((v - vmin) / span)).filled())),
    )?;
    draw_swing_limit(&mut chart, window)?;
    // Colour bar: the value range of this panel, in degrees.
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(36)
        .margin_bottom(48)
        .margin_right(8)
        .y_label_area_size(52)
        .build_cartesian_2d(0f32..1f32, vmin..vmin + span)?;
    cb.configure_mesh()
        .disable_x_mesh()
        .disable_x_axis()
        .disable_y_mesh()
        .y_label_formatter(&|v| format!("{v:.0}"))
        .y_desc("degrees")
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .draw()?;
    let steps = 64;
    cb.draw_series((0..steps).map(|k| {
        let (a, b) = (vmin + span * k as f32 / steps as f32, vmin + span * (k + 1) as f32 / steps as f32);
        Rectangle::new([(0.0, a), (1.0, b)], viridis(f64::from(k) / f64::from(steps - 1)).filled())
    }))?;
    Ok(())
}

/// The circle `|s| = 180°` beyond which no swing lies, where it is inside `window` (plotters
/// would pin points outside onto the frame).
pub(crate) fn draw_swing_limit<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf32, plotters::coord::types::RangedCoordf32>,
    >,
    (x0, x1, y0, y1): (f32, f32, f32, f32),
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let circle: Vec<(f32, f32)> = (0..=720)
        .map(|d| {
            let a = (d as f32 / 2.0).to_radians();
            (180.0 * a.cos(), 180.0 * a.sin())
        })
        .collect();
    let inside = |&(x, y): &(f32, f32)| (x0..=x1).contains(&x) && (y0..=y1).contains(&y);
    for run in circle.chunk_by(|a, b| inside(a) == inside(b)).filter(|r| inside(&r[0])) {
        chart.draw_series(LineSeries::new(run.iter().copied(), RGBColor(120, 120, 120)))?;
    }
    Ok(())
}

/// Renders `draw` into a `width × height` RGB picture, encoded as PNG.
pub(crate) fn render_png(
    (width, height): (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<()>,
) -> Result<Vec<u8>> {
    register_font();
    let mut rgb = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
    }
    let mut bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut bytes, width, height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(&rgb)?;
    }
    Ok(bytes)
}

/// Fig. 2 of the paper for one joint: its occupied swing bins over `(s1, s2)` in degrees, in
/// three panels coloured by the smoothed `tau_min`, `tau_max` and `tau_max − tau_min`; the
/// grey circle is `|s| = 180°`.
///
/// # Errors
/// If drawing fails.
pub fn swing_occupancy(model: &JointModel) -> Result<Vec<u8>> {
    let map = model.map();
    let window = swing_window(&[map]);
    let title = format!(
        "{}: {} occupied swing bins of {}° ({:.1} % of the swing disk), from {} frames",
        model.joint(),
        map.occupied_bins(),
        map.grid().bin_deg(),
        100.0 * map.swing_disk_fraction(),
        map.samples()
    );
    render_png((1560, 560), |root| {
        let (head, body) = root.split_vertically(44);
        head.titled(&title, (FONT, 24))?;
        let panels = body.split_evenly((1, 3));
        // One colour scale for both bounds, so a colour is the same twist in either panel.
        let (lo, hi) = map.twist_range().unwrap_or((0.0, 0.0));
        let bounds = (lo.to_degrees(), hi.to_degrees());
        let widest = map.valid_bins().map(|(_, iv)| bin_twists(iv).1.to_degrees()).fold(0.0, f32::max);
        let width = (0.0, widest);
        draw_bins_panel(&panels[0], map, window, "τ min (smoothed)", bounds, |[lo, _], _| lo)?;
        draw_bins_panel(&panels[1], map, window, "τ max (smoothed)", bounds, |[_, hi], _| hi)?;
        draw_bins_panel(&panels[2], map, window, "allowed twist width", width, |_, covered| covered)?;
        Ok(())
    })
    .with_context(|| format!("{}: cannot draw the swing occupancy picture", model.joint()))
}

/// Green for valid, red for invalid, as in the paper's Fig. 4.
const VALID: RGBColor = RGBColor(30, 160, 60);
const INVALID: RGBColor = RGBColor(215, 40, 40);

/// Fig. 4 of the paper for one joint: `samples` synthetic samples drawn as the paper does
/// (cube-uniform, labelled by Eq. 6, a quarter valid), in the `(s1, s2, tau)` cube in
/// degrees, valid green and invalid red; and `(s1, s2)` slices of `isValid` at three twists
/// across the joint's twist range (green valid; red an occupied swing with the twist outside
/// its interval; pale red an unoccupied swing).
///
/// # Errors
/// If drawing fails.
pub fn synthetic_samples(model: &JointModel, samples: usize, seed: u64) -> Result<Vec<u8>> {
    let map = model.map();
    let sets = SampledSets::draw(map, samples, Sampling::of(map.mode()), &mut rng(seed));
    let taus = slice_twists(map);
    let title = format!(
        "{}: {} valid (green) and {} invalid (red) synthetic samples; (s1, s2) slices of isValid",
        model.joint(),
        sets.valid.len(),
        sets.invalid.len()
    );
    render_png((1200, 1270), |root| {
        let (head, body) = root.split_vertically(74);
        let (line1, line2) = head.split_vertically(40);
        line1.titled(&title, (FONT, 22))?;
        line2.titled(
            "slices: green valid; red: occupied swing, twist outside its interval; pink: unoccupied swing",
            (FONT, 17),
        )?;
        let panels = body.split_evenly((2, 2));
        draw_cube(&panels[0], &sets)?;
        for (panel, &tau) in panels[1..].iter().zip(&taus) {
            draw_slice(panel, map, swing_window(&[map]), "", tau)?;
        }
        Ok(())
    })
    .with_context(|| format!("{}: cannot draw the synthetic samples picture", model.joint()))
}

/// The paper's and the calibrated region of one joint side by side: `(s1, s2)` slices of
/// `isValid` at the same three twists, the paper's map above, the calibrated limits below,
/// over the window of both.
///
/// # Errors
/// If drawing fails.
pub fn paper_vs_calibrated(paper: &JointModel, calibrated: &JointModel) -> Result<Vec<u8>> {
    let taus = slice_twists(paper.map());
    let window = swing_window(&[paper.map(), calibrated.map()]);
    let volume = |m: &JointModel| 100.0 * m.map().so3_volume();
    let title = format!(
        "{}: paper map (top, {:.2} % of SO(3)) and calibrated limits (bottom, {:.2} % of SO(3)), {} frames",
        paper.joint(),
        volume(paper),
        volume(calibrated),
        paper.map().samples()
    );
    render_png((1500, 1040), |root| {
        let (head, body) = root.split_vertically(44);
        head.titled(&title, (FONT, 22))?;
        let panels = body.split_evenly((2, 3));
        for (row, (model, name)) in [(paper, "paper: "), (calibrated, "calibrated: ")].into_iter().enumerate() {
            for (col, &tau) in taus.iter().enumerate() {
                draw_slice(&panels[3 * row + col], model.map(), window, name, tau)?;
            }
        }
        Ok(())
    })
    .with_context(|| format!("{}: cannot draw the paper-vs-calibrated picture", paper.joint()))
}

/// Colours of the limits on a trade-off picture, in the order given.
const SERIES: [RGBColor; 5] =
    [RGBColor(0, 114, 178), RGBColor(213, 94, 0), RGBColor(0, 158, 115), RGBColor(204, 121, 167), RGBColor(86, 86, 86)];

/// One picture per joint of `evaluations[0]`, `dir/JOINT_tradeoff.png` ([`write_pictures`]): the share of the data's
/// frames accepted against the share of SO(3) accepted, for every set of limits: calibrated
/// limits as their curve over the coverages kept (the level used ringed), every map as a dot and
/// every discriminator as a triangle. Up and to the left is better.
///
/// # Errors
/// If drawing a picture fails (`dir` is then as it was) or writing one does.
pub fn tradeoffs(evaluations: &[crate::eval::Evaluation], dir: &Path) -> Result<()> {
    let Some(main) = evaluations.first() else { return Ok(()) };
    let pictures = main
        .joints
        .par_iter()
        .map(|joint| {
            let series: Vec<(&str, &crate::eval::JointEval)> = evaluations
                .iter()
                .filter_map(|e| e.joints.iter().find(|j| j.joint == joint.joint).map(|j| (e.limits.as_str(), j)))
                .collect();
            Ok((format!("{}_tradeoff.png", joint.joint), tradeoff(&joint.joint, &series)?))
        })
        .collect::<Result<Vec<_>>>()?;
    write_pictures(dir, &pictures)
}

/// `path` made absolute, with links and `..` resolved as far as it exists (its nearest existing
/// ancestor canonicalised, the rest appended): one folder is seen as one whether it exists yet
/// or not, and whatever links lead to it.
///
/// # Errors
/// If the current folder cannot be read (for a relative path).
pub fn resolved(path: &Path) -> std::io::Result<std::path::PathBuf> {
    let absolute = std::path::absolute(path)?;
    for base in absolute.ancestors() {
        if let Ok(real) = std::fs::canonicalize(base) {
            let rest = absolute.strip_prefix(base).unwrap_or(Path::new(""));
            // Joining an empty rest would add a trailing separator to a shown path.
            return Ok(if rest.as_os_str().is_empty() { real } else { real.join(rest) });
        }
    }
    Ok(absolute)
}

/// Checks that `dir` can take pictures: it is a folder, or does not exist yet and the nearest
/// part of its path that exists is a folder.
///
/// # Errors
/// If `dir`, or the nearest of its parents that exists, is not a folder.
pub fn check_folder(dir: &Path) -> Result<()> {
    // The nearest part of the path that exists must be a folder, or the folder cannot be made.
    let existing =
        dir.ancestors().filter(|p| !p.as_os_str().is_empty()).find_map(|p| Some((p, std::fs::metadata(p).ok()?)));
    match existing {
        Some((p, m)) if !m.is_dir() => {
            bail!("{}: not a folder; expected a folder to write the pictures into", shown_path(p))
        }
        _ => Ok(()),
    }
}

/// Checks, before the work that draws them, that `dir` (given by `option`) can take pictures
/// ([`check_folder`]) and lies in no set of limits, whose writer replaces the set whole and
/// refuses files its manifest does not list (pictures added there would stop the next
/// `train maps --out` of that set).
///
/// # Errors
/// As [`check_folder`], or if `dir` or a parent holds a set's manifest.
pub fn check_picture_folder(option: &str, dir: &Path) -> Result<()> {
    check_folder(dir)?;
    // Resolved, so that `set/../beside` is beside the set and a link into a set is in it.
    let real = resolved(dir)?;
    if let Some(set) = real.ancestors().find(|p| p.join(joint_limits::MANIFEST_FILE).is_file()) {
        bail!(
            "{option} {}: {} is a set of limits (it holds {}), which takes no files but its own; pass a folder outside it (`train maps --plot` alone puts the pictures into the set it writes)",
            shown_path(dir),
            shown_path(set),
            joint_limits::MANIFEST_FILE
        );
    }
    Ok(())
}

/// How a refused or failed picture write says that every picture in the folder is as it was.
const NONE_REPLACED: &str = "none was replaced";

/// Checks that no picture of `names` has a folder in its place in `dir`: a rename over a folder
/// fails, so such a target is refused before any picture is drawn or written.
///
/// # Errors
/// If `dir/NAME` is a folder for a name of `names`.
pub fn check_targets<'a>(dir: &Path, names: impl IntoIterator<Item = &'a str>) -> Result<()> {
    match names.into_iter().find(|name| dir.join(name).is_dir()) {
        Some(name) => bail!(
            "{}: cannot write the pictures: {} is a folder; expected a picture file or none; {NONE_REPLACED}",
            shown_path(dir),
            shown(name)
        ),
        None => Ok(()),
    }
}

/// Writes `pictures`, `(file name, PNG bytes)`, into the folder `dir` (created if missing), once
/// all are drawn: each is written to a temporary file beside its target and synced, and only when
/// all are written are they renamed over their targets, so that a failure to write one replaces
/// none. A folder of pictures named on a command line may hold other files (documentation beside
/// them), so it is added to, not replaced whole as a set of limits is ([`SetWriter`]).
///
/// # Errors
/// If `dir` is not a folder, a picture's target is a folder, or a file cannot be written (the
/// message names it): no picture in `dir` has then been replaced. If a rename fails part-way
/// (a target the system will not let go of, as a file held open on Windows), the message says
/// how many were replaced before it.
pub fn write_pictures(dir: &Path, pictures: &[(String, Vec<u8>)]) -> Result<()> {
    use std::io::Write as _;
    check_folder(dir)?;
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create the folder", shown_path(dir)))?;
    // Unique per process and call, as write_atomic's, so that two writers never share one.
    static CALLS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = |name: &str| dir.join(format!(".{name}.{}.{call}.tmp", std::process::id()));
    let fail = |e: &dyn std::fmt::Display, replaced: usize| {
        let replaced = match replaced {
            0 => NONE_REPLACED.to_owned(),
            k => format!("{k} of {} were replaced before it", pictures.len()),
        };
        anyhow::anyhow!("{}: cannot write the pictures: {e}; {replaced}", shown_path(dir))
    };
    check_targets(dir, pictures.iter().map(|(name, _)| name.as_str()))?;
    let written = pictures.par_iter().try_for_each(|(name, bytes)| {
        let write = || -> std::io::Result<()> {
            let mut f = std::fs::File::create(tmp(name))?;
            f.write_all(bytes)?;
            f.sync_all()
        };
        write().map_err(|e| format!("{}: {e}", shown(name)))
    });
    let clean = || {
        for (name, _) in pictures {
            let _ = std::fs::remove_file(tmp(name));
        }
    };
    if let Err(e) = written {
        clean();
        return Err(fail(&e, 0));
    }
    for (k, (name, _)) in pictures.iter().enumerate() {
        if let Err(e) = std::fs::rename(tmp(name), dir.join(name)) {
            clean();
            return Err(fail(&format!("{}: {e}", shown(name)), k));
        }
    }
    Ok(())
}

fn tradeoff(joint: &str, series: &[(&str, &crate::eval::JointEval)]) -> Result<Vec<u8>> {
    let pct = |v: f64| 100.0 * v;
    let points: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|(_, j)| {
            let net = j.net_volume.zip(j.net_accept);
            j.curve.iter().map(|p| (p.volume, p.accept)).chain([(j.map_volume, j.map_accept)]).chain(net)
        })
        .map(|(v, a)| (pct(v), pct(a)))
        .collect();
    let x1 = points.iter().map(|p| p.0).fold(1.0, f64::max) * 1.1;
    let y0 = (points.iter().map(|p| p.1).fold(100.0, f64::min) - 0.5).floor().max(0.0);
    let frames = series.first().map_or(0, |s| s.1.frames);
    render_png((1000, 720), |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(format!("{joint}: frames accepted against rotations accepted ({frames} frames)"), (FONT, 22))
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..x1, y0..100.2)?;
        chart
            .configure_mesh()
            .x_desc("volume: % of SO(3) accepted (lower is tighter)")
            .y_desc("% of the data's frames accepted")
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 17))
            .draw()?;
        for (k, (label, j)) in series.iter().enumerate() {
            let colour = SERIES[k % SERIES.len()];
            let style = ShapeStyle::from(colour).filled();
            if j.curve.is_empty() {
                let map = (pct(j.map_volume), pct(j.map_accept));
                chart
                    .draw_series(std::iter::once(Circle::new(map, 7, style)))?
                    .label(format!("{label}: map"))
                    .legend(move |(x, y)| Circle::new((x + 10, y), 6, style));
            } else {
                let curve: Vec<(f64, f64)> = j.curve.iter().map(|p| (pct(p.volume), pct(p.accept))).collect();
                chart
                    .draw_series(LineSeries::new(curve.clone(), colour.stroke_width(2)))?
                    .label(format!("{label}: map at each coverage"))
                    .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
                chart.draw_series(curve.iter().map(|&c| Circle::new(c, 4, style)))?;
                for (p, &c) in j.curve.iter().zip(&curve) {
                    let text = crate::eval::coverage_label(p);
                    chart.draw_series(std::iter::once(Text::new(text, (c.0, c.1), (FONT, 14).into_font())))?;
                    if p.chosen {
                        chart.draw_series(std::iter::once(Circle::new(c, 9, colour.stroke_width(2))))?;
                    }
                }
            }
            if let Some(net) = j.net_volume.zip(j.net_accept) {
                let net = (pct(net.0), pct(net.1));
                chart
                    .draw_series(std::iter::once(TriangleMarker::new(net, 9, style)))?
                    .label(format!("{label}: discriminator"))
                    .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 7, style));
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .label_font((FONT, 15))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    })
    .with_context(|| format!("{joint}: cannot draw the trade-off picture"))
}

/// Three twists, degrees, at which slices of `isValid` show the map: the 10th, 50th and 90th
/// percentiles of the occupied bins' interval midpoints, so each slice cuts through data.
fn slice_twists(map: &LookupMap) -> Vec<f32> {
    let mut mids: Vec<f32> = map
        .valid_bins()
        .map(|(_, iv)| {
            let ([lo, hi], _) = bin_twists(iv);
            (lo + hi) / 2.0
        })
        .collect();
    if mids.is_empty() {
        return vec![-90.0, 0.0, 90.0];
    }
    mids.sort_by(f32::total_cmp);
    [0.1, 0.5, 0.9].iter().map(|q| mids[((mids.len() - 1) as f32 * q) as usize].to_degrees().round()).collect()
}

/// The sampled sets as a 3D scatter over the cube `[−180°, 180°]³`: s1 and s2 across, tau up.
fn draw_cube(area: &DrawingArea<BitMapBackend<'_>, Shift>, sets: &SampledSets) -> Result<()> {
    let r = -180f32..180f32;
    let mut chart = ChartBuilder::on(area)
        .caption("the samples in the (s1, s2, τ) cube, degrees", (FONT, 18))
        .margin(16)
        .build_cartesian_3d(r.clone(), r.clone(), r)?;
    chart.with_projection(|mut p| {
        p.yaw = 0.6;
        p.pitch = 0.35;
        p.scale = 0.85;
        p.into_matrix()
    });
    let deg = |v: &f32| format!("{v:.0}°");
    chart
        .configure_axes()
        .label_style((FONT, 13))
        .x_labels(5)
        .y_labels(5)
        .z_labels(5)
        .x_formatter(&deg)
        .y_formatter(&deg)
        .z_formatter(&deg)
        .light_grid_style(RGBColor(230, 230, 230))
        .max_light_lines(1)
        .draw()?;
    let point = |l: &joint_limits::sampling::Labelled| {
        let [s1, s2, tau] = l.st.to_degrees();
        (s1, tau, s2)
    };
    let name = (FONT, 18).into_font().color(&BLACK);
    chart.draw_series([
        Text::new("s1", (0.0, -180.0, 260.0), name.clone()),
        Text::new("s2", (260.0, -180.0, 0.0), name.clone()),
        Text::new("τ", (-180.0, 215.0, 180.0), name),
    ])?;
    chart.draw_series(sets.invalid.iter().map(|l| Circle::new(point(l), 2, INVALID.mix(0.35).filled())))?;
    chart.draw_series(sets.valid.iter().map(|l| Circle::new(point(l), 2, VALID.filled())))?;
    Ok(())
}

/// `isValid` over the occupied region's window at twist `tau_deg`.
fn draw_slice(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    map: &LookupMap,
    window: (f32, f32, f32, f32),
    caption: &str,
    tau_deg: f32,
) -> Result<()> {
    let (x0, x1, y0, y1) = window;
    let caption = format!("{caption}isValid(s1, s2, τ = {tau_deg:.0}°)");
    let mut chart = swing_chart(area, &caption, (18, 12), window, false)?;
    chart.draw_series(std::iter::once(Rectangle::new([(x0, y0), (x1, y1)], RGBColor(250, 205, 205).filled())))?;
    // Every bin with a twist interval: for the paper's map the occupied ones.
    chart.draw_series(map.valid_bins().map(|(b, _)| {
        let (s1, s2) = map.grid().centre(b);
        let colour = if map.is_valid(SwingTwist::new(s1, s2, tau_deg.to_radians())) { VALID } else { INVALID };
        Rectangle::new(bin_rect(map, b), colour.filled())
    }))?;
    draw_swing_limit(&mut chart, window)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use joint_limits::{Grid, JointSpec, LookupMapBuilder, Provenance, Skeleton};
    use rand::RngExt;

    fn model() -> JointModel {
        let mut b = LookupMapBuilder::new(Grid::PAPER);
        let mut rng = rng(3);
        for _ in 0..20_000 {
            let (s1, s2) = (rng.random_range(-0.6..0.9), rng.random_range(-0.4..0.5));
            b.add(SwingTwist::new(s1, s2, rng.random_range(-0.8..0.3 + s1)));
        }
        let s = Skeleton::h36m();
        let spec = JointSpec::from_skeleton(&s, s.index_of("Spine").unwrap()).unwrap();
        JointModel::from_map(spec, b.build(), Provenance::default())
    }

    #[cfg(unix)]
    #[test]
    fn a_path_is_resolved_through_links_whether_or_not_it_exists() {
        let root = tempfile::tempdir().unwrap();
        let real = root.path().join("real");
        std::fs::create_dir(&real).unwrap();
        let link = root.path().join("link");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        let real = std::fs::canonicalize(&real).unwrap();
        assert_eq!(resolved(&link.join("set/plots")).unwrap(), real.join("set/plots"));
        assert_eq!(resolved(&link).unwrap(), real);
        assert_eq!(resolved(&root.path().join("real/../link/x")).unwrap(), real.join("x"));
    }

    #[test]
    fn a_picture_folder_under_a_file_is_refused_naming_the_file() {
        let root = tempfile::tempdir().unwrap();
        let file = root.path().join("afile");
        std::fs::write(&file, "x").unwrap();
        let e = check_picture_folder("--plot", &file.join("sub/deeper")).unwrap_err().to_string();
        assert_eq!(e, format!("{}: not a folder; expected a folder to write the pictures into", file.display()));
        check_picture_folder("--plot", &root.path().join("new/deeper")).unwrap();
        check_picture_folder("--plot", root.path()).unwrap();
    }

    /// `eval --plot SET` added pictures the set's manifest does not list, and the next
    /// `train maps --out SET` refused the set as holding foreign files.
    #[test]
    fn a_picture_folder_in_a_set_of_limits_is_refused() {
        let root = tempfile::tempdir().unwrap();
        let root = std::fs::canonicalize(root.path()).unwrap();
        let set = root.join("set");
        std::fs::create_dir(&set).unwrap();
        std::fs::write(set.join(joint_limits::MANIFEST_FILE), "{}").unwrap();
        for dir in [set.clone(), set.join("plots"), set.join("new/deeper")] {
            let e = check_picture_folder("--plot-shared", &dir).unwrap_err().to_string();
            assert_eq!(
                e,
                format!(
                    "--plot-shared {}: {} is a set of limits (it holds manifest.jlset), which takes no files but its own; pass a folder outside it (`train maps --plot` alone puts the pictures into the set it writes)",
                    dir.display(),
                    set.display()
                )
            );
        }
        check_picture_folder("--plot", &root.join("beside")).unwrap();
        check_picture_folder("--plot", &set.join("../beside")).unwrap();
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(&set, root.join("link")).unwrap();
            assert!(check_picture_folder("--plot", &root.join("link/plots")).is_err());
        }
    }

    /// The decoded PNG's size and the share of its pixels close to `colour`.
    fn png_share(bytes: &[u8], colour: RGBColor) -> ((u32, u32), f64) {
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        let px = &buf[..info.buffer_size()];
        let near = px.chunks_exact(3).filter(|p| {
            (i32::from(p[0]) - i32::from(colour.0)).abs()
                + (i32::from(p[1]) - i32::from(colour.1)).abs()
                + (i32::from(p[2]) - i32::from(colour.2)).abs()
                < 30
        });
        ((info.width, info.height), near.count() as f64 / (px.len() / 3) as f64)
    }

    #[test]
    fn pictures_show_the_map() {
        let m = model();
        // Viridis' dark end marks the smallest tau_min: some bins are drawn in it.
        let (size, dark) = png_share(&swing_occupancy(&m).unwrap(), viridis(0.0));
        assert_eq!(size, (1560, 560));
        assert!(dark > 0.0005, "{dark}");
        let (size, green) = png_share(&synthetic_samples(&m, 4000, 1).unwrap(), VALID);
        assert_eq!(size, (1200, 1270));
        assert!(green > 0.01, "{green}");
    }

    #[test]
    fn window_covers_the_occupied_bins() {
        let m = model();
        let (x0, x1, y0, y1) = swing_window(&[m.map()]);
        // Samples span s1 ∈ [−34°, 52°], s2 ∈ [−23°, 29°]: the square window holds them.
        assert!(x0 <= -34.0 && x1 >= 52.0 && y0 <= -23.0 && y1 >= 29.0, "{x0} {x1} {y0} {y1}");
        assert!((x1 - x0 - (y1 - y0)).abs() <= 20.0);
        let f = m.map().swing_disk_fraction();
        assert!(f > 0.01 && f < 0.06, "{f}");
        // Two maps' window holds both: a second map far from the first widens it.
        let mut far = LookupMapBuilder::new(Grid::PAPER);
        far.add(SwingTwist::new(-1.5, 1.2, 0.0));
        let far = far.build();
        let (a0, a1, b0, b1) = swing_window(&[m.map(), &far]);
        assert!(a0 <= -86.0 && a1 >= 52.0 && b0 <= -23.0 && b1 >= 69.0, "{a0} {a1} {b0} {b1}");
        assert_eq!(swing_window(&[m.map()]), (x0, x1, y0, y1));
    }
}
