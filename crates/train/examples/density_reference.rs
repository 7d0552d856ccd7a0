//! The simple voxel-density reference that the calibrated limits are measured against in the
//! README's protocol (build from S1, S5, S6, S7; judge S8), rebuilt from its description.
//!
//! It shares with the calibrated limits only the reading of the data (the readers, the
//! swing-twist maps, `train`'s joint list and its grouping of files by subject) and the Haar
//! measure of a swing cell: its own voxel binning, blur, ranking and level rule.
//!
//! - 2° voxels in `(s1, s2, tau)`, `s1` and `s2` clamped to `[−π, π)`, `tau` periodic;
//! - per training subject a histogram; a fold pools all subjects but one;
//! - an isotropic Gaussian blur of σ ∈ {0.75, 1, 1.5, 2, 2.5, 3} voxels, cut at 3σ,
//!   periodic in `tau`, then the density per unit of Haar measure
//!   (`sin θ / θ · ds1 ds2 · dτ / 2π` over `4π`, θ the swing angle);
//! - the region at mass fraction `p`: the densest voxels holding `p` of the blurred mass;
//! - `p` is the *median* over the leave-one-subject-out folds of the fraction whose region
//!   accepts 99 % of the held-out subject; σ is the one of smallest mean fold volume;
//! - the region of all training subjects at that σ and `p` is judged on the test subject.
//!
//! Volumes are exact sums of the voxels' Haar measure (no sampling).
//!
//! With `--learning-curve` it also prints, per joint at the reference's σ, how much of a
//! held-out subject the densest region of a given volume misses when it learns from one, two
//! or three of the training subjects (the mean over every subset and every training subject
//! outside it), and how much of the test subject it misses learning from all four: whether
//! the final limits' fourth subject, or the test subject itself, explains their figures there.
//!
//! With `--mirror` it asks whether a joint's mirror partner (LeftArm for RightArm) adds to what its
//! own frames say of a person not seen. Mirrored in the body's sagittal plane (normal x, in the
//! Human3.6M rest frames, which are the world's), a local rotation `(w, x, y, z)` becomes
//! `(w, x, −y, −z)`, and each joint frame (y along the bone, x lateral) keeps that form, so the mirror of
//! `(s1, s2, tau)` is `(s1, −s2, −tau)`: on the voxels, `i2 → N−1−i2`, `it → N−1−it`. It prints
//! first, for each of the eight sign patterns, how much of the partner's mirrored frames lies
//! outside the joint's own region of 10 % of SO(3) at σ 1.5 (the mirror should miss least); then,
//! per σ, the smallest volume at which the mean over the four leave-one-subject-out folds of the
//! held-out subject's acceptance reaches 99 %, from the joint's own frames and from them pooled
//! with the partner's mirrored frames, and how much of the test subject the region of all training
//! subjects accepts at that volume.
//!
//! With `--offsets` it asks whether people differ by where their frames lie, a shift of one
//! distribution, which a model of the shift between subjects could then expect. Each
//! subject's offset is its mean voxel (the circular mean in `tau`) minus the mean of the
//! training subjects' means. It prints, per σ, the smallest volume at which the mean held-out
//! acceptance over the four folds reaches 99 %: from the frames as they are; from the
//! subjects moved onto their common mean with each held-out subject moved there too (an
//! oracle: what lining people up by their means gains, were a new person's mean known); and
//! from the offset model, the moved subjects spread by 64 draws of a Gaussian of
//! the offsets' sample covariance times `c` ∈ {0.5, 1, 2} (`c` of smallest volume, the
//! held-out subject as it is), with how much of the test subject its region of all four
//! accepts at that volume.
//!
//! ```sh
//! cargo run --release -p train --example density_reference -- ../shared/data/h36m [--learning-curve] [--mirror] [--offsets]
//! ```

use anyhow::{Context, Result, bail};
use joint_limits::{MotionReader, MotionSamples, SwingTwist};
use rayon::prelude::*;
use std::f64::consts::PI;
use std::path::PathBuf;
use train::eval::accepted_percent;

/// Voxels along each axis (2° each).
const N: usize = 180;
/// The subjects the reference is built from, and the one it is judged on.
const TRAIN: [&str; 4] = ["S1", "S5", "S6", "S7"];
const TEST: &str = "S8";
/// Blurs tried, in voxels.
const SIGMAS: [f64; 6] = [0.75, 1.0, 1.5, 2.0, 2.5, 3.0];
/// The held-out acceptance each fold's `p` is chosen for.
const COVERAGE: f64 = 0.99;

fn bin_of(x: f32) -> i64 {
    ((f64::from(x) + PI) / (2.0 * PI) * N as f64).floor() as i64
}

/// The voxel of a rotation: `(i2 · N + i1) · N + it`.
fn voxel(st: SwingTwist) -> usize {
    let swing = |x: f32| bin_of(x).clamp(0, N as i64 - 1) as usize;
    voxel_at([swing(st.s1), swing(st.s2), bin_of(st.tau).rem_euclid(N as i64) as usize])
}

/// The voxel of bins `[i1, i2, it]`.
fn voxel_at([i1, i2, it]: [usize; 3]) -> usize {
    (i2 * N + i1) * N + it
}

/// The bins `[i1, i2, it]` of voxel `v`.
fn bins_of(v: usize) -> [usize; 3] {
    [v / N % N, v / (N * N), v % N]
}

/// Haar measure of every voxel as a fraction of SO(3), indexed by swing cell `i2 · N + i1`
/// (every twist bin of a cell has the same).
fn haar() -> Vec<f64> {
    (0..N * N).map(|c| joint_limits::swing_cell_measure(c % N, c / N) / N as f64).collect()
}

/// A dense histogram of voxel indices, optionally of several subjects pooled.
fn histogram<'a>(subjects: impl IntoIterator<Item = &'a [usize]>) -> Vec<f64> {
    let mut h = vec![0.0; N * N * N];
    for voxels in subjects {
        for &v in voxels {
            h[v] += 1.0;
        }
    }
    h
}

/// Separable Gaussian blur of σ voxels, cut at 3σ and normalised; periodic along `tau`
/// (stride 1), zero beyond the grid along `s1` (stride N) and `s2` (stride N²).
fn blur(h: &[f64], sigma: f64) -> Vec<f64> {
    let r = (3.0 * sigma).ceil() as i64;
    let mut k: Vec<f64> = (-r..=r).map(|i| (-((i * i) as f64) / (2.0 * sigma * sigma)).exp()).collect();
    let total: f64 = k.iter().sum();
    k.iter_mut().for_each(|v| *v /= total);
    let mut a = h.to_vec();
    for (stride, periodic) in [(1, true), (N, false), (N * N, false)] {
        let mut b = vec![0.0; a.len()];
        for (v, &x) in a.iter().enumerate().filter(|(_, x)| **x != 0.0) {
            let c = (v / stride) % N;
            for (j, &kv) in k.iter().enumerate() {
                let mut t = c as i64 + j as i64 - r;
                if periodic {
                    t = t.rem_euclid(N as i64);
                } else if !(0..N as i64).contains(&t) {
                    continue;
                }
                b[v - c * stride + t as usize * stride] += x * kv;
            }
        }
        a = b;
    }
    a
}

/// Voxels by density per unit Haar measure, densest first, with the cumulated mass fraction
/// and volume.
struct Ranking {
    order: Vec<usize>,
    mass: Vec<f64>,
    volume: Vec<f64>,
}

impl Ranking {
    fn new(training: &[f64], sigma: f64, haar: &[f64]) -> Self {
        let blurred = blur(training, sigma);
        let total: f64 = blurred.iter().sum();
        let density = |v: usize| blurred[v] / haar[v / N];
        let mut order: Vec<usize> = (0..blurred.len()).filter(|&v| blurred[v] > 0.0 && haar[v / N] > 0.0).collect();
        order.sort_by(|&x, &y| density(y).total_cmp(&density(x)).then(x.cmp(&y)));
        let (mut m, mut vol) = (0.0, 0.0);
        let (mass, volume) = order
            .iter()
            .map(|&v| {
                m += blurred[v] / total;
                vol += haar[v / N];
                (m, vol)
            })
            .unzip();
        Self { order, mass, volume }
    }

    /// The number of voxels in the region of mass fraction `p`.
    fn len_at(&self, p: f64) -> usize {
        (self.mass.partition_point(|&m| m < p) + 1).min(self.order.len())
    }

    fn acceptance(&self, held: &[f64], len: usize) -> f64 {
        self.order[..len].iter().map(|&v| held[v]).sum::<f64>() / held.iter().sum::<f64>()
    }

    /// The fraction of `held` outside the densest region of each volume in `volumes` (the
    /// whole support's miss where a volume exceeds the support).
    fn misses_at(&self, held: &[f64], volumes: &[f64]) -> Vec<f64> {
        volumes
            .iter()
            .map(|&volume| {
                let len = (self.volume.partition_point(|&v| v < volume) + 1).min(self.order.len());
                1.0 - self.acceptance(held, len)
            })
            .collect()
    }

    /// The smallest mass fraction whose region accepts `coverage` of `held` (1 if none).
    fn mass_for(&self, held: &[f64], coverage: f64) -> f64 {
        let (total, mut sum) = (held.iter().sum::<f64>(), 0.0);
        for (&v, &m) in self.order.iter().zip(&self.mass) {
            sum += held[v];
            if sum >= coverage * total {
                return m;
            }
        }
        1.0
    }
}

struct Figures {
    sigma: f64,
    p: f64,
    fold_acceptance: Vec<f64>,
    fold_volume: f64,
    test_acceptance: f64,
    test_volume: f64,
    /// With `--learning-curve`: see [`learning_curve`].
    learning_curve: Option<Vec<Vec<f64>>>,
}

/// The reference of one joint from its training subjects' voxels, judged on `test`; with
/// `curve`, its learning curve too.
fn reference(train: &[&[usize]], test: &[usize], haar: &[f64], curve: bool) -> Figures {
    let held: Vec<Vec<f64>> = train.iter().map(|&s| histogram([s])).collect();
    // (σ, p, mean fold volume, fold acceptances) of the blur of smallest mean fold volume.
    let mut best: Option<(f64, f64, f64, Vec<f64>)> = None;
    for sigma in SIGMAS {
        let folds: Vec<Ranking> = (0..train.len())
            .map(|k| {
                let others = train.iter().enumerate().filter(|(i, _)| *i != k).map(|(_, &s)| s);
                Ranking::new(&histogram(others), sigma, haar)
            })
            .collect();
        let mut ps: Vec<f64> = folds.iter().zip(&held).map(|(r, h)| r.mass_for(h, COVERAGE)).collect();
        ps.sort_by(f64::total_cmp);
        let n = ps.len();
        let p = if n % 2 == 1 { ps[n / 2] } else { 0.5 * (ps[n / 2 - 1] + ps[n / 2]) };
        let fold_volume = folds.iter().map(|r| r.volume[r.len_at(p) - 1]).sum::<f64>() / n as f64;
        if best.as_ref().is_none_or(|b| fold_volume < b.2) {
            let acceptance = folds.iter().zip(&held).map(|(r, h)| r.acceptance(h, r.len_at(p))).collect();
            best = Some((sigma, p, fold_volume, acceptance));
        }
    }
    let (sigma, p, fold_volume, fold_acceptance) = best.expect("at least one blur");
    let all = Ranking::new(&histogram(train.iter().copied()), sigma, haar);
    let len = all.len_at(p);
    let test = histogram([test]);
    Figures {
        sigma,
        p,
        fold_acceptance,
        fold_volume,
        test_acceptance: all.acceptance(&test, len),
        test_volume: all.volume[len - 1],
        learning_curve: curve.then(|| learning_curve(train, &held, &all, &test, sigma, haar)),
    }
}

/// Volumes (fractions of SO(3)) at which the learning curve is read.
const CURVE_VOLUMES: [f64; 4] = [0.02, 0.05, 0.10, 0.20];

/// Per number of training subjects learnt from (1 to all but one), the mean miss of a held-out
/// training subject (`held`: their histograms) at each of [`CURVE_VOLUMES`]; then the miss of
/// `test` by `all`, the region learnt from every training subject.
fn learning_curve(
    train: &[&[usize]],
    held: &[Vec<f64>],
    all: &Ranking,
    test: &[f64],
    sigma: f64,
    haar: &[f64],
) -> Vec<Vec<f64>> {
    let n = train.len();
    let mut rows: Vec<Vec<f64>> = (1..n)
        .map(|k| {
            let mut sum = vec![0.0; CURVE_VOLUMES.len()];
            let mut pairs = 0.0;
            for subset in (0u32..1 << n).filter(|s| s.count_ones() as usize == k) {
                let inside = |i: usize| subset & (1 << i) != 0;
                let ranking = Ranking::new(&histogram((0..n).filter(|&i| inside(i)).map(|i| train[i])), sigma, haar);
                for i in (0..n).filter(|&i| !inside(i)) {
                    sum.iter_mut().zip(ranking.misses_at(&held[i], &CURVE_VOLUMES)).for_each(|(a, m)| *a += m);
                    pairs += 1.0;
                }
            }
            sum.iter().map(|a| a / pairs).collect()
        })
        .collect();
    rows.push(all.misses_at(test, &CURVE_VOLUMES));
    rows
}

/// `voxels` mirrored by sign pattern `signs` (bit 0 negates `s1`, bit 1 `s2`, bit 2 `tau`).
fn mirrored(voxels: &[usize], signs: u8) -> Vec<usize> {
    let flip = |i: usize, bit: u8| if signs & bit != 0 { N - 1 - i } else { i };
    voxels
        .iter()
        .map(|&v| {
            let [i1, i2, it] = bins_of(v);
            voxel_at([flip(i1, 1), flip(i2, 2), flip(it, 4)])
        })
        .collect()
}

/// The sagittal mirror's sign pattern: `(s1, −s2, −tau)`.
const MIRROR: u8 = 2 | 4;
/// The blur (voxels) of the joint's own region in the sign check.
const CHECK_SIGMA: f64 = 1.5;
/// The volume (fraction of SO(3)) of the joint's own region in the sign check.
const CHECK_VOLUME: f64 = 0.10;

/// The smallest volume at which the mean over `folds` of the acceptance of their held-out
/// subjects (`held`, in the same order) reaches `coverage`.
fn volume_for(folds: &[Ranking], held: &[Vec<f64>], coverage: f64) -> f64 {
    let mean = |volume: f64| {
        folds.iter().zip(held).map(|(r, h)| 1.0 - r.misses_at(h, &[volume])[0]).sum::<f64>() / folds.len() as f64
    };
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if mean(mid) >= coverage { hi = mid } else { lo = mid }
    }
    hi
}

/// The `--mirror` tables of joint `j` and its partner `m` (`subjects[s][j]`: subject `s`'s
/// voxels of joint `j`, the training subjects first, the test subject last).
fn mirror_rows(name: &str, subjects: &[Vec<Vec<usize>>], j: usize, m: usize, haar: &[f64]) -> (String, String) {
    let n = TRAIN.len();
    let own = Ranking::new(&histogram(subjects[..n].iter().map(|s| s[j].as_slice())), CHECK_SIGMA, haar);
    let misses: Vec<String> = (0..8u8)
        .map(|signs| {
            let partner: Vec<Vec<usize>> = subjects[..n].iter().map(|s| mirrored(&s[m], signs)).collect();
            format!("{:.1}", own.misses_at(&histogram(partner.iter().map(Vec::as_slice)), &[CHECK_VOLUME])[0] * 100.0)
        })
        .collect();
    let check = format!("| {name} | {} |\n", misses.join(" | "));
    let partner: Vec<Vec<usize>> = subjects[..n].iter().map(|s| mirrored(&s[m], MIRROR)).collect();
    let pooled = |inside: &[usize], with_partner: bool| {
        let theirs: &[usize] = if with_partner { inside } else { &[] };
        histogram(
            inside.iter().map(|&i| subjects[i][j].as_slice()).chain(theirs.iter().map(|&i| partner[i].as_slice())),
        )
    };
    let test = histogram([subjects[n][j].as_slice()]);
    let held: Vec<Vec<f64>> = (0..n).map(|k| histogram([subjects[k][j].as_slice()])).collect();
    let all: Vec<usize> = (0..n).collect();
    let mut rows = String::new();
    for sigma in SIGMAS {
        let mut cells = Vec::new();
        for with_partner in [false, true] {
            let folds: Vec<Ranking> = (0..n)
                .map(|k| {
                    let others: Vec<usize> = (0..n).filter(|&i| i != k).collect();
                    Ranking::new(&pooled(&others, with_partner), sigma, haar)
                })
                .collect();
            let volume = volume_for(&folds, &held, COVERAGE);
            let accepted = 1.0 - Ranking::new(&pooled(&all, with_partner), sigma, haar).misses_at(&test, &[volume])[0];
            cells.push(format!("{:.2} | {}", volume * 100.0, accepted_percent(accepted)));
        }
        rows += &format!("| {name} | {sigma} | {} |\n", cells.join(" | "));
    }
    (check, rows)
}

fn main() -> Result<()> {
    let mut args: Vec<_> = std::env::args_os().skip(1).collect();
    let curve = args.iter().position(|a| a == "--learning-curve").map(|i| args.remove(i)).is_some();
    let mirror = args.iter().position(|a| a == "--mirror").map(|i| args.remove(i)).is_some();
    let offsets = args.iter().position(|a| a == "--offsets").map(|i| args.remove(i)).is_some();
    let root = match args.first() {
        Some(dir) => PathBuf::from(dir),
        None => std::env::var_os("JOINT_LIMITS_DATA")
            .map_or_else(|| PathBuf::from("../shared/data"), PathBuf::from)
            .join("h36m"),
    };
    let files = train::data::find_files(&root)?;
    let Some(first) = files.first() else { bail!("{}: no mocap files", root.display()) };
    let skeleton = MotionReader::open(first, None)?.skeleton().clone();
    let specs = train::data::limited_specs(&skeleton);
    // Per subject (TRAIN, then TEST), per joint, the voxel of every frame.
    let by_subject = train::calibrate::folds(&files, train::calibrate::Folds::Subjects);
    let subjects: Vec<Vec<Vec<usize>>> = TRAIN
        .iter()
        .chain([&TEST])
        .map(|name| {
            let Some((_, mine)) = by_subject.iter().find(|(s, _)| s == name) else {
                bail!("{}: no files of subject {name}", root.display());
            };
            let per_file = mine
                .par_iter()
                .map(|path| -> Result<Vec<Vec<usize>>> {
                    let (reader, decomposition) = train::data::open_matching(path, None, first, &specs)?;
                    let mut samples = MotionSamples::new(reader, &decomposition);
                    let mut voxels = vec![Vec::new(); specs.len()];
                    while let Some(frame) = samples.next_frame()? {
                        for (st, v) in frame.iter().zip(&mut voxels) {
                            v.extend(st.map(voxel));
                        }
                    }
                    Ok(voxels)
                })
                .collect::<Result<Vec<_>>>()?;
            Ok((0..specs.len()).map(|j| per_file.iter().flat_map(|f| f[j].iter().copied()).collect()).collect())
        })
        .collect::<Result<_>>()
        .with_context(|| format!("reading {}", root.display()))?;
    for (name, per_joint) in TRAIN.iter().chain([&TEST]).zip(&subjects) {
        if let Some((spec, _)) = specs.iter().zip(per_joint).find(|(_, v)| v.is_empty()) {
            bail!("{}: subject {name} has no frames of {}", root.display(), spec.name());
        }
    }
    let haar = haar();
    let figures: Vec<Figures> = (0..specs.len())
        .into_par_iter()
        .map(|j| {
            let train: Vec<&[usize]> = subjects[..TRAIN.len()].iter().map(|s| s[j].as_slice()).collect();
            reference(&train, &subjects[TRAIN.len()][j], &haar, curve)
        })
        .collect();
    println!(
        "Voxel-density reference: built from {}, judged on {TEST}; held-out acceptance per fold in the order {}; %",
        TRAIN.join(", "),
        TRAIN.join(", ")
    );
    println!();
    println!("| joint | σ (voxels) | p | held-out acceptance | mean fold volume | {TEST} accepted | {TEST} volume |");
    println!("|---|---:|---:|---|---:|---:|---:|");
    for (spec, f) in specs.iter().zip(&figures) {
        let folds: Vec<String> = f.fold_acceptance.iter().map(|a| format!("{:.1}", a * 100.0)).collect();
        println!(
            "| {} | {} | {:.5} | {} | {:.2} | {} | {:.2} |",
            spec.name(),
            f.sigma,
            f.p,
            folds.join(", "),
            f.fold_volume * 100.0,
            accepted_percent(f.test_acceptance),
            f.test_volume * 100.0
        );
    }
    if mirror {
        print_mirror(&specs, &subjects, &haar);
    }
    if offsets {
        print_offsets(&specs, &subjects, &haar);
    }
    if !curve {
        return Ok(());
    }
    let volumes: Vec<String> = CURVE_VOLUMES.iter().map(|v| format!("{:.0} %", v * 100.0)).collect();
    println!();
    println!(
        "Learning curve at the reference's σ: % of a held-out subject outside the densest region of each volume, \
         learning from k of {} (mean over every subset and every training subject outside it), then of {TEST} learning from all",
        TRAIN.join(", ")
    );
    println!();
    println!("| joint | judged on | {} |", volumes.join(" | "));
    println!("|---|---|{}", "---:|".repeat(volumes.len()));
    for (spec, rows) in specs.iter().zip(&figures).filter_map(|(s, f)| Some((s, f.learning_curve.as_ref()?))) {
        for (k, row) in rows.iter().enumerate() {
            let judged = if k + 1 < rows.len() {
                format!("held out, k = {}", k + 1)
            } else {
                format!("{TEST}, k = {}", TRAIN.len())
            };
            let misses: Vec<String> = row.iter().map(|m| format!("{:.2}", m * 100.0)).collect();
            println!("| {} | {judged} | {} |", spec.name(), misses.join(" | "));
        }
    }
    Ok(())
}

/// The `--mirror` tables (see the module's documentation).
fn print_mirror(specs: &[joint_limits::JointSpec], subjects: &[Vec<Vec<usize>>], haar: &[f64]) {
    let names: Vec<&str> = specs.iter().map(|s| s.name()).collect();
    let partner = |name: &str| {
        let other = match (name.strip_prefix("Left"), name.strip_prefix("Right")) {
            (Some(rest), _) => format!("Right{rest}"),
            (_, Some(rest)) => format!("Left{rest}"),
            _ => return None,
        };
        names.iter().position(|n| *n == other)
    };
    let rows: Vec<(String, String)> = (0..specs.len())
        .into_par_iter()
        .filter_map(|j| Some(mirror_rows(names[j], subjects, j, partner(names[j])?, haar)))
        .collect();
    println!();
    println!(
        "Mirror check: % of the partner's frames ({}), mirrored by each sign pattern of (s1, s2, tau), \
         outside the joint's own region of {:.0} % of SO(3) at σ {CHECK_SIGMA}",
        TRAIN.join(", "),
        CHECK_VOLUME * 100.0
    );
    println!();
    println!("| joint | + + + | − + + | + − + | − − + | + + − | − + − | + − − | − − − |");
    println!("|---|{}", "---:|".repeat(8));
    rows.iter().for_each(|(check, _)| print!("{check}"));
    println!();
    println!(
        "Pooling the mirrored partner: % of SO(3) at which the mean held-out acceptance over the folds of {} \
         reaches {:.0} % (100.00: not within the density's support), and % of {TEST} the region of all four accepts at that volume",
        TRAIN.join(", "),
        COVERAGE * 100.0
    );
    println!();
    println!("| joint | σ (voxels) | own: volume | own: {TEST} accepted | pooled: volume | pooled: {TEST} accepted |");
    println!("|---|---:|---:|---:|---:|---:|");
    rows.iter().for_each(|(_, r)| print!("{r}"));
}

/// A subject's mean voxel coordinates `(i1, i2, it)`, `it` a circular mean, unwrapped to lie
/// within half a turn of `near`.
fn mean_coordinates(voxels: &[usize], near: f64) -> [f64; 3] {
    let n = voxels.len() as f64;
    let (mut a, mut b, mut c, mut s) = (0.0, 0.0, 0.0, 0.0);
    for &v in voxels {
        let [i1, i2, it] = bins_of(v);
        a += i1 as f64;
        b += i2 as f64;
        let t = it as f64 / N as f64 * 2.0 * PI;
        c += t.cos();
        s += t.sin();
    }
    let mut t = s.atan2(c).rem_euclid(2.0 * PI) / (2.0 * PI) * N as f64;
    t -= ((t - near) / N as f64).round() * N as f64;
    [a / n, b / n, t]
}

/// `voxels` moved by `d` voxels (`s1`, `s2` clamped to the grid, `tau` periodic).
fn shifted(voxels: &[usize], d: [f64; 3]) -> Vec<usize> {
    let [d1, d2, dt] = d.map(|x| x.round() as i64);
    let clamp = |i: usize, d: i64| (i as i64 + d).clamp(0, N as i64 - 1) as usize;
    voxels
        .iter()
        .map(|&v| {
            let [i1, i2, it] = bins_of(v);
            voxel_at([clamp(i1, d1), clamp(i2, d2), (it as i64 + dt).rem_euclid(N as i64) as usize])
        })
        .collect()
}

/// Draws of the offset model per fold.
const OFFSET_DRAWS: usize = 64;

/// [`OFFSET_DRAWS`] draws of the offset model for `offsets` (`d_i`: each subject's mean minus
/// the mean of the means): `sqrt(c / (n − 1)) · Σ z_i · d_i`, `z_i` standard normal, whose
/// covariance is `c` times the offsets' sample covariance.
fn offset_draws(offsets: &[[f64; 3]], c: f64, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = joint_limits::sampling::rng(seed);
    let scale = (c / (offsets.len() as f64 - 1.0)).sqrt();
    (0..OFFSET_DRAWS)
        .map(|_| {
            let mut d = [0.0; 3];
            for o in offsets {
                let z = f64::from(joint_limits::sampling::normal(&mut rng));
                (0..3).for_each(|k| d[k] += scale * z * o[k]);
            }
            d
        })
        .collect()
}

/// Spreads tried for the offset model, as multiples of the offsets' sample covariance.
const SPREADS: [f64; 3] = [0.5, 1.0, 2.0];

/// The subjects' offsets (mean minus the mean of the means) and that centre.
fn subject_offsets(voxels: &[&[usize]]) -> (Vec<[f64; 3]>, [f64; 3]) {
    let first = mean_coordinates(voxels[0], 0.0);
    let means: Vec<[f64; 3]> = voxels.iter().map(|v| mean_coordinates(v, first[2])).collect();
    let centre = [0, 1, 2].map(|k| means.iter().map(|m| m[k]).sum::<f64>() / means.len() as f64);
    (means.iter().map(|m| [0, 1, 2].map(|k| m[k] - centre[k])).collect(), centre)
}

/// The histogram of `voxels` (one slice per subject) each moved to the common centre, then
/// spread by `draws` (none: aligned only).
fn aligned_histogram(voxels: &[&[usize]], draws: &[[f64; 3]]) -> Vec<f64> {
    let (offsets, _) = subject_offsets(voxels);
    let aligned: Vec<Vec<usize>> = voxels.iter().zip(&offsets).map(|(v, d)| shifted(v, d.map(|x| -x))).collect();
    let pooled = histogram(aligned.iter().map(Vec::as_slice));
    if draws.is_empty() {
        return pooled;
    }
    let occupied: Vec<usize> = (0..pooled.len()).filter(|&v| pooled[v] > 0.0).collect();
    let mut h = vec![0.0; pooled.len()];
    for d in draws {
        for (&v, &w) in occupied.iter().zip(shifted(&occupied, *d).iter()) {
            h[w] += pooled[v] / draws.len() as f64;
        }
    }
    h
}

/// The `--offsets` row of joint `j`: per σ, the volume at which the mean held-out acceptance of
/// the four folds reaches 99 % from the frames as they are, from subjects moved onto a common
/// mean with each held-out subject moved too (an oracle: it knows the held-out subject's mean),
/// and from the offset model (moved subjects spread by draws of their offsets' covariance
/// times each of [`SPREADS`], the held-out subject as it is), with the S8 acceptance of the
/// region of all four at that volume; then the joint's summary row, the smallest volume of
/// each over the blurs.
fn offset_rows(name: &str, subjects: &[Vec<Vec<usize>>], j: usize, haar: &[f64]) -> (String, String) {
    let n = TRAIN.len();
    let voxels: Vec<&[usize]> = subjects[..n].iter().map(|s| s[j].as_slice()).collect();
    let test = histogram([subjects[n][j].as_slice()]);
    let held: Vec<Vec<f64>> = voxels.iter().map(|v| histogram([*v])).collect();
    let others = |k: usize| -> Vec<&[usize]> { (0..n).filter(|&i| i != k).map(|i| voxels[i]).collect() };
    let mut rows = String::new();
    // The smallest (volume, setting) from the frames as they are, moved (the oracle) and
    // modelled; no setting while 99 % is not reached.
    let (mut own_best, mut oracle_best, mut model_best) = ((1.0, None), (1.0, None), (1.0, None));
    for sigma in SIGMAS {
        let own: Vec<Ranking> = (0..n).map(|k| Ranking::new(&histogram(others(k)), sigma, haar)).collect();
        let own_volume = volume_for(&own, &held, COVERAGE);
        let oracle: Vec<Ranking> =
            (0..n).map(|k| Ranking::new(&aligned_histogram(&others(k), &[]), sigma, haar)).collect();
        let moved: Vec<Vec<f64>> = (0..n)
            .map(|k| {
                let (_, centre) = subject_offsets(&others(k));
                let mean = mean_coordinates(voxels[k], centre[2]);
                histogram([shifted(voxels[k], [0, 1, 2].map(|i| centre[i] - mean[i])).as_slice()])
            })
            .collect();
        let oracle_volume = volume_for(&oracle, &moved, COVERAGE);
        let mut best: Option<(f64, f64)> = None;
        for c in SPREADS {
            let folds: Vec<Ranking> = (0..n)
                .map(|k| {
                    let o = others(k);
                    let draws = offset_draws(&subject_offsets(&o).0, c, k as u64);
                    Ranking::new(&aligned_histogram(&o, &draws), sigma, haar)
                })
                .collect();
            let volume = volume_for(&folds, &held, COVERAGE);
            if best.is_none_or(|b| volume < b.1) {
                best = Some((c, volume));
            }
        }
        let (c, model_volume) = best.expect("a spread");
        let draws = offset_draws(&subject_offsets(&voxels).0, c, n as u64);
        let all = Ranking::new(&aligned_histogram(&voxels, &draws), sigma, haar);
        let own_all = Ranking::new(&histogram(voxels.iter().copied()), sigma, haar);
        let model_accepted = 1.0 - all.misses_at(&test, &[model_volume])[0];
        rows += &format!(
            "| {name} | {sigma} | {:.2} | {} | {:.2} | {c} | {:.2} | {} |\n",
            own_volume * 100.0,
            accepted_percent(1.0 - own_all.misses_at(&test, &[own_volume])[0]),
            oracle_volume * 100.0,
            model_volume * 100.0,
            accepted_percent(model_accepted),
        );
        // A volume of 1 is 99 % not reached within the density's support.
        for (best, volume, setting) in [
            (&mut own_best, own_volume, format!("σ {sigma}")),
            (&mut oracle_best, oracle_volume, format!("σ {sigma}")),
            (&mut model_best, model_volume, format!("σ {sigma}, c {c}; {TEST} {}", accepted_percent(model_accepted))),
        ] {
            if volume < best.0 {
                *best = (volume, Some(setting));
            }
        }
    }
    let cell = |(volume, setting): (f64, Option<String>)| match setting {
        Some(setting) => format!("{:.2} ({setting})", volume * 100.0),
        None => "not reached".to_owned(),
    };
    (rows, format!("| {name} | {} | {} | {} |\n", cell(own_best), cell(oracle_best), cell(model_best)))
}

/// The `--offsets` table (see the module's documentation).
fn print_offsets(specs: &[joint_limits::JointSpec], subjects: &[Vec<Vec<usize>>], haar: &[f64]) {
    let rows: Vec<(String, String)> =
        (0..specs.len()).into_par_iter().map(|j| offset_rows(specs[j].name(), subjects, j, haar)).collect();
    println!();
    println!(
        "Subject offsets: % of SO(3) at which the mean held-out acceptance over the folds of {} reaches {:.0} % \
         (100.00: not within the density's support), and % of {TEST} the region of all four accepts at that volume",
        TRAIN.join(", "),
        COVERAGE * 100.0
    );
    println!();
    println!(
        "| joint | σ (voxels) | own: volume | own: {TEST} accepted | oracle-aligned: volume | spread c | offset model: volume | offset model: {TEST} accepted |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    rows.iter().for_each(|(r, _)| print!("{r}"));
    println!();
    println!("The smallest volume of each over the blurs, with its setting");
    println!();
    println!("| joint | own | oracle-aligned | offset model |");
    println!("|---|---:|---:|---:|");
    rows.iter().for_each(|(_, s)| print!("{s}"));
}
