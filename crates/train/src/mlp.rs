//! The CPU trainer: one-hidden-layer MLPs `3 → h → 1` (paper §4.2).
//!
//! Inputs are `(s1, s2, tau) / π ∈ [−1, 1]³`, the hidden layer has an [`Activation`], the
//! output a sigmoid; the loss is the mean binary cross-entropy, minimised by Adam over
//! mini-batches holding equal numbers of valid and invalid samples (§4.2). Training stops
//! early when the validation accuracy has not improved for [`TrainConfig::patience`] epochs and
//! returns the weights of the best validation epoch.
//!
//! Forward and backward passes are written by hand for a whole mini-batch at a time, as a
//! structure of arrays (one array per input, one per hidden unit) so that the loops over
//! samples vectorise; the gradient is checked against finite differences in the tests. The
//! hidden `tanh` and the sigmoid are the core crate's [`fast_math`] functions, and accuracy is
//! measured with the core crate's [`Discriminator`], so the figures are those of the shipped
//! inference code.
//!
//! A run is deterministic: the same configuration, data and generator give the same network
//! on any thread count (a run is single-threaded; parallelism is over networks).
//!
//! # Why tanh by default
//! Measured on the shipped Human3.6M maps with `train table` (default settings, 20 networks
//! per size, seed 1; `--activation relu` for ReLU), and for speed on one thread of the
//! 2-core development machine, fastest of 5 networks / 200 calls while other builds ran
//! (`cargo bench -p train --bench train` shows the same ratio):
//!
//! | | tanh | ReLU |
//! |---|---|---|
//! | mean Table 1 accuracy over the 14 joints | 98.49 % | 98.44 % |
//! | joints where it is the more accurate | 10 of 14 | 4 of 14 |
//! | smallest margin over the paper's accuracy | +0.11 pp (Head) | +0.03 pp (RightArm) |
//! | one network of `train bench` (h=8, 20 epochs) | 45 ms | 32 ms |
//! | batched probabilities per second (h=8) | 267 M | 770 M |
//!
//! ReLU trains about 1.4× and infers about 3× faster (no division per hidden unit), but is
//! slightly less accurate on most joints, and its piecewise-linear boundary is not the
//! smooth implicit function of §5. tanh meets the speed targets (≤ 0.1 s to train a network,
//! ≤ 100 ns a query), so it is the default.

use joint_limits::fast_math::{self, sigmoid};
use joint_limits::sampling::{Labelled, SampleRng};
use joint_limits::{Activation, Discriminator, DiscriminatorWeights};
use ndarray::{Array1, Array2, ArrayView1, ArrayViewMut1, Axis, s};
use rand::RngExt;
use rand::seq::SliceRandom;

/// Hyper-parameters of one training run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TrainConfig {
    /// Hidden units.
    pub hidden: usize,
    /// Hidden activation.
    pub activation: Activation,
    /// Adam's step size at the start.
    pub learning_rate: f32,
    /// The step size decays linearly to `learning_rate · final_lr_fraction` at `max_epochs`
    /// (1 keeps it constant).
    pub final_lr_fraction: f32,
    /// Samples per mini-batch, half valid and half invalid (even).
    pub batch: usize,
    /// Epochs at most.
    pub max_epochs: usize,
    /// Stop after this many epochs without a better validation accuracy (`None`: never).
    pub patience: Option<usize>,
}

/// Adam's decay rates and guard (Kingma & Ba's defaults).
const BETA1: f32 = 0.9;
const BETA2: f32 = 0.999;
const EPSILON: f32 = 1e-8;

/// Lanes of the accumulators in the backward pass: the loops over samples vectorise on them.
const LANES: usize = 8;

/// An MLP's parameters, flat: `w1` (`hidden × 3`, row-major), `b1`, `w2` (`hidden` each),
/// `b2`; the order of [`DiscriminatorWeights`].
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    /// Hidden units.
    pub hidden: usize,
    /// Hidden activation.
    pub activation: Activation,
    /// The `5·hidden + 1` parameters.
    pub params: Array1<f32>,
}

impl Mlp {
    /// Glorot-uniform weights for tanh, He-uniform for ReLU (`w1`, `w2`), zero biases.
    #[must_use]
    pub fn init(hidden: usize, activation: Activation, rng: &mut SampleRng) -> Self {
        let gain = match activation {
            Activation::Tanh => 1.0,
            Activation::Relu => 2f32.sqrt(),
        };
        let r1 = gain * (6.0 / (3.0 + hidden as f32)).sqrt();
        let r2 = (6.0 / (hidden as f32 + 1.0)).sqrt();
        let mut params = Array1::zeros(5 * hidden + 1);
        params.slice_mut(s![..3 * hidden]).mapv_inplace(|_| rng.random_range(-r1..r1));
        params.slice_mut(s![4 * hidden..5 * hidden]).mapv_inplace(|_| rng.random_range(-r2..r2));
        Self { hidden, activation, params }
    }

    /// The inference network of these parameters.
    ///
    /// # Panics
    /// If a parameter is not finite (training diverged).
    #[must_use]
    pub fn to_discriminator(&self) -> Discriminator {
        let h = self.hidden;
        let p = self.params.as_slice().expect("contiguous");
        Discriminator::new(DiscriminatorWeights {
            activation: self.activation,
            w1: p[..3 * h].to_vec(),
            b1: p[3 * h..4 * h].to_vec(),
            w2: p[4 * h..5 * h].to_vec(),
            b2: p[5 * h],
        })
        .expect("trained parameters: finite, of matching lengths, far below f32's range")
    }

    /// The mean binary cross-entropy over a batch and its gradient (into `grad`, same layout
    /// as [`Self::params`]). `inputs` is `3 × n` (scaled), `labels` 1 for valid, 0 for invalid.
    ///
    /// # Panics
    /// If the shapes disagree.
    pub fn loss_and_gradient(
        &self,
        inputs: ndarray::ArrayView2<f32>,
        labels: ArrayView1<f32>,
        grad: ArrayViewMut1<f32>,
    ) -> f64 {
        let mut ws = Workspace::new(self.hidden, inputs.ncols());
        for (x, row) in ws.x.iter_mut().zip(inputs.axis_iter(Axis(0))) {
            x.iter_mut().zip(row).for_each(|(x, &r)| *x = r);
        }
        ws.y.iter_mut().zip(labels).for_each(|(y, &l)| *y = l);
        let mut grad = grad;
        let g = grad.as_slice_mut().expect("contiguous gradient");
        step(self, &mut ws, g, true)
    }
}

/// Buffers of one mini-batch, reused across batches.
struct Workspace {
    /// Inputs, one array per input.
    x: [Vec<f32>; 3],
    /// Labels, 1 or 0.
    y: Vec<f32>,
    /// Hidden activations, `hidden × batch`.
    act: Array2<f32>,
    /// Output logits, then their gradients.
    z: Vec<f32>,
    /// One hidden unit's gradient before the activation.
    da: Vec<f32>,
    /// Ones, for sums as dot products.
    ones: Vec<f32>,
}

impl Workspace {
    fn new(hidden: usize, batch: usize) -> Self {
        Self {
            x: std::array::from_fn(|_| vec![0.0; batch]),
            y: vec![0.0; batch],
            act: Array2::zeros((hidden, batch)),
            z: vec![0.0; batch],
            da: vec![0.0; batch],
            ones: vec![1.0; batch],
        }
    }
}

/// Forward and backward pass over the batch in `ws`: writes the gradient of the mean loss
/// into `grad` and returns the mean loss if `with_loss` (else 0).
///
/// Runs 8 samples per instruction with AVX2 where the CPU has it (4 with SSE2 otherwise). No
/// fused multiply-adds: the operations and their order are the same on either path, so the
/// results are bit for bit the same on every x86-64 CPU.
fn step(mlp: &Mlp, ws: &mut Workspace, grad: &mut [f32], with_loss: bool) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has been checked to support AVX2.
        return unsafe { step_avx2(mlp, ws, grad, with_loss) };
    }
    step_portable(mlp, ws, grad, with_loss)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn step_avx2(mlp: &Mlp, ws: &mut Workspace, grad: &mut [f32], with_loss: bool) -> f64 {
    step_portable(mlp, ws, grad, with_loss)
}

#[inline(always)]
fn step_portable(mlp: &Mlp, ws: &mut Workspace, grad: &mut [f32], with_loss: bool) -> f64 {
    let h = mlp.hidden;
    let n = ws.z.len();
    let p = mlp.params.as_slice().expect("contiguous");
    let (w1, b1, w2, b2) = (&p[..3 * h], &p[3 * h..4 * h], &p[4 * h..5 * h], p[5 * h]);
    let relu = mlp.activation == Activation::Relu;
    let [x0, x1, x2] = &ws.x;
    let z = ws.z.as_mut_slice();

    // Forward: a = W1·x + b1, act = f(a), z = w2·act + b2.
    z.fill(b2);
    for (k, mut row) in ws.act.axis_iter_mut(Axis(0)).enumerate() {
        let act = row.as_slice_mut().expect("rows");
        let (a0, a1, a2, b, v) = (w1[3 * k], w1[3 * k + 1], w1[3 * k + 2], b1[k], w2[k]);
        for i in 0..n {
            let a = b + a0 * x0[i] + a1 * x1[i] + a2 * x2[i];
            let t = if relu { a.max(0.0) } else { fast_math::tanh(a) };
            act[i] = t;
            z[i] += v * t;
        }
    }

    // Output: dL/dz = (sigmoid(z) − y) / n; the loss softplus(z) − y·z, computed stably.
    let y = &ws.y;
    let mut loss = 0.0f64;
    if with_loss {
        for i in 0..n {
            let zi = f64::from(z[i]);
            loss += zi.max(0.0) - f64::from(y[i]) * zi + (-zi.abs()).exp().ln_1p();
        }
        loss /= n as f64;
    }
    let inv_n = 1.0 / n as f32;
    for i in 0..n {
        z[i] = (sigmoid(z[i]) - y[i]) * inv_n;
    }
    let dz: &[f32] = z;

    // Backward, per hidden unit: da = dz·w2·f'(a), then five dot products over the batch.
    let (gw1, rest) = grad.split_at_mut(3 * h);
    let (gb1, rest) = rest.split_at_mut(h);
    let (gw2, gb2) = rest.split_at_mut(h);
    let ones = &ws.ones[..];
    gb2[0] = dot(dz, ones);
    let da = ws.da.as_mut_slice();
    for (k, row) in ws.act.axis_iter(Axis(0)).enumerate() {
        let act = row.as_slice().expect("rows");
        let v = w2[k];
        for ((d, &t), &g) in da.iter_mut().zip(act).zip(dz) {
            let slope = if relu { if t > 0.0 { 1.0 } else { 0.0 } } else { 1.0 - t * t };
            *d = g * v * slope;
        }
        gw2[k] = dot(dz, act);
        gb1[k] = dot(da, ones);
        gw1[3 * k] = dot(da, x0);
        gw1[3 * k + 1] = dot(da, x1);
        gw1[3 * k + 2] = dot(da, x2);
    }
    loss
}

/// `Σ a[i]·b[i]` in [`LANES`] lanes summed in a fixed order (vectorises; deterministic).
#[inline(always)]
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; LANES];
    let (ca, cb) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let tail: f32 = ca.remainder().iter().zip(cb.remainder()).map(|(x, y)| x * y).sum();
    for (ca, cb) in ca.zip(cb) {
        for l in 0..LANES {
            acc[l] += ca[l] * cb[l];
        }
    }
    pairwise(&acc) + tail
}

/// The sum of the lanes, in a fixed order.
#[inline(always)]
fn pairwise(a: &[f32; LANES]) -> f32 {
    ((a[0] + a[4]) + (a[1] + a[5])) + ((a[2] + a[6]) + (a[3] + a[7]))
}

/// Adam's state for one parameter vector.
struct Adam {
    m: Vec<f32>,
    v: Vec<f32>,
    t: i32,
}

impl Adam {
    fn new(n: usize) -> Self {
        Self { m: vec![0.0; n], v: vec![0.0; n], t: 0 }
    }

    /// One bias-corrected step of size `lr` along `grad`.
    fn step(&mut self, params: &mut [f32], grad: &[f32], lr: f32) {
        self.t += 1;
        let (c1, c2) = (1.0 - BETA1.powi(self.t), 1.0 - BETA2.powi(self.t));
        let step = lr * c2.sqrt() / c1;
        for (((p, &g), m), v) in params.iter_mut().zip(grad).zip(&mut self.m).zip(&mut self.v) {
            *m = BETA1 * *m + (1.0 - BETA1) * g;
            *v = BETA2 * *v + (1.0 - BETA2) * g * g;
            *p -= step * *m / (v.sqrt() + EPSILON * c2.sqrt());
        }
    }
}

/// A training set as a structure of arrays: scaled inputs and the indices of each class.
pub struct TrainingSet {
    /// `3 × n` inputs `(s1, s2, tau) / π`.
    inputs: Array2<f32>,
    /// Indices of the valid samples.
    valid: Vec<u32>,
    /// Indices of the invalid samples.
    invalid: Vec<u32>,
}

impl TrainingSet {
    /// The set of `samples`.
    #[must_use]
    pub fn new(samples: &[Labelled]) -> Self {
        let mut inputs = Array2::zeros((3, samples.len()));
        for (i, l) in samples.iter().enumerate() {
            let x = Discriminator::input(l.st);
            for (r, &xi) in x.iter().enumerate() {
                inputs[[r, i]] = xi;
            }
        }
        let index =
            |want: bool| samples.iter().enumerate().filter(|(_, l)| l.valid == want).map(|(i, _)| i as u32).collect();
        Self { inputs, valid: index(true), invalid: index(false) }
    }

    /// Samples held.
    #[must_use]
    pub fn len(&self) -> usize {
        self.inputs.ncols()
    }

    /// Whether the set is empty.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Test-split figures, percentages of the samples judged.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Confusion {
    /// Correct judgements, %.
    pub accuracy: f32,
    /// Invalid samples judged valid, %.
    pub false_positive: f32,
    /// Valid samples judged invalid, %.
    pub false_negative: f32,
}

/// How `d` judges `samples` (all zero for no samples).
#[must_use]
pub fn evaluate(d: &Discriminator, samples: &[Labelled]) -> Confusion {
    if samples.is_empty() {
        return Confusion::default();
    }
    let st: Vec<_> = samples.iter().map(|l| l.st).collect();
    let mut out = vec![false; st.len()];
    d.classify(&st, &mut out);
    let (mut fp, mut fn_) = (0usize, 0usize);
    for (l, &v) in samples.iter().zip(&out) {
        match (l.valid, v) {
            (false, true) => fp += 1,
            (true, false) => fn_ += 1,
            _ => {}
        }
    }
    let pct = |k: usize| (100.0 * k as f64 / samples.len() as f64) as f32;
    Confusion { accuracy: pct(samples.len() - fp - fn_), false_positive: pct(fp), false_negative: pct(fn_) }
}

/// A trained network and how its training went.
#[derive(Clone, Debug)]
pub struct Trained {
    /// The network of the best validation epoch.
    pub discriminator: Discriminator,
    /// Its validation figures.
    pub validation: Confusion,
    /// Epochs run.
    pub epochs: usize,
    /// The epoch (1-based) whose weights were kept.
    pub best_epoch: usize,
}

/// Trains one network on `train`, choosing the epoch by accuracy on `validation`.
///
/// Each epoch shuffles the valid and the invalid samples and pairs them into batches of
/// `batch / 2` of each, as many as the smaller class fills (§4.2: equal numbers per batch).
///
/// # Panics
/// If `batch` is odd or zero, a class of `train` is smaller than `batch / 2`, or `hidden` is 0.
#[must_use]
pub fn train(cfg: &TrainConfig, train: &TrainingSet, validation: &[Labelled], rng: &mut SampleRng) -> Trained {
    assert!(cfg.batch >= 2 && cfg.batch.is_multiple_of(2), "the batch must be even and positive, not {}", cfg.batch);
    assert!(cfg.hidden > 0, "a network needs a hidden unit");
    let half = cfg.batch / 2;
    assert!(
        train.valid.len() >= half && train.invalid.len() >= half,
        "{} valid and {} invalid training samples cannot fill batches of {half} of each",
        train.valid.len(),
        train.invalid.len()
    );
    let mut mlp = Mlp::init(cfg.hidden, cfg.activation, rng);
    let mut adam = Adam::new(mlp.params.len());
    let mut grad = vec![0.0f32; mlp.params.len()];
    let mut ws = Workspace::new(cfg.hidden, cfg.batch);
    ws.y[..half].fill(1.0);
    ws.y[half..].fill(0.0);
    let rows: Vec<ArrayView1<f32>> = train.inputs.axis_iter(Axis(0)).collect();
    let inputs: Vec<&[f32]> = rows.iter().map(|r| r.to_slice().expect("rows")).collect();
    let (mut valid, mut invalid) = (train.valid.clone(), train.invalid.clone());
    let batches = valid.len().min(invalid.len()) / half;
    let mut best = (evaluate(&mlp.to_discriminator(), validation), mlp.params.clone(), 0usize);
    let mut epoch = 0;
    while epoch < cfg.max_epochs {
        epoch += 1;
        let progress = (epoch - 1) as f32 / cfg.max_epochs as f32;
        let lr = cfg.learning_rate * (1.0 - (1.0 - cfg.final_lr_fraction) * progress);
        valid.shuffle(rng);
        invalid.shuffle(rng);
        for b in 0..batches {
            let picks = valid[b * half..(b + 1) * half].iter().chain(&invalid[b * half..(b + 1) * half]);
            for (j, &i) in picks.enumerate() {
                for (x, from) in ws.x.iter_mut().zip(&inputs) {
                    x[j] = from[i as usize];
                }
            }
            step(&mlp, &mut ws, &mut grad, false);
            adam.step(mlp.params.as_slice_mut().expect("contiguous"), &grad, lr);
        }
        let score = evaluate(&mlp.to_discriminator(), validation);
        if score.accuracy > best.0.accuracy {
            best = (score, mlp.params.clone(), epoch);
        }
        if cfg.patience.is_some_and(|p| epoch - best.2 >= p) {
            break;
        }
    }
    mlp.params = best.1;
    Trained { discriminator: mlp.to_discriminator(), validation: best.0, epochs: epoch, best_epoch: best.2 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use joint_limits::SwingTwist;
    use joint_limits::sampling::{rng, uniform_cube};

    /// A batch of random inputs in [−1, 1]³ with random labels.
    fn batch(n: usize, rng: &mut SampleRng) -> (Array2<f32>, Array1<f32>) {
        let x = Array2::from_shape_fn((3, n), |_| rng.random_range(-1.0..1.0));
        let y = Array1::from_shape_fn(n, |_| if rng.random::<bool>() { 1.0 } else { 0.0 });
        (x, y)
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let mut rng = rng(3);
        for &activation in Activation::ALL {
            // 37 samples: four lane chunks and a remainder.
            let (x, y) = batch(37, &mut rng);
            let mut mlp = Mlp::init(5, activation, &mut rng);
            // Non-zero biases so every parameter matters.
            mlp.params.mapv_inplace(|p| p + rng.random_range(-0.5..0.5));
            let mut grad = Array1::zeros(mlp.params.len());
            let loss = mlp.loss_and_gradient(x.view(), y.view(), grad.view_mut());
            assert!(loss > 0.1 && loss.is_finite());
            let mut scratch = Array1::zeros(mlp.params.len());
            for j in 0..mlp.params.len() {
                let eps = 1e-2f32;
                let mut plus = mlp.clone();
                plus.params[j] += eps;
                let mut minus = mlp.clone();
                minus.params[j] -= eps;
                let lp = plus.loss_and_gradient(x.view(), y.view(), scratch.view_mut());
                let lm = minus.loss_and_gradient(x.view(), y.view(), scratch.view_mut());
                let numeric = (lp - lm) / (2.0 * f64::from(eps));
                let analytic = f64::from(grad[j]);
                assert!(
                    (numeric - analytic).abs() <= 2e-3 * numeric.abs().max(analytic.abs()) + 2e-5,
                    "{activation:?} parameter {j}: finite difference {numeric}, gradient {analytic}"
                );
            }
        }
    }

    #[test]
    fn loss_is_binary_cross_entropy() {
        // One hidden unit, w2 = 0: the output is sigmoid(b2) for every sample.
        let mlp =
            Mlp { hidden: 1, activation: Activation::Tanh, params: Array1::from(vec![0.3, -0.2, 0.1, 0.0, 0.0, 0.7]) };
        let x = Array2::zeros((3, 4));
        let y = Array1::from(vec![1.0, 0.0, 1.0, 1.0]);
        let mut grad = Array1::zeros(6);
        let loss = mlp.loss_and_gradient(x.view(), y.view(), grad.view_mut());
        let p = 1.0 / (1.0 + (-0.7f64).exp());
        let expected = -(3.0 * p.ln() + (1.0 - p).ln()) / 4.0;
        assert!((loss - expected).abs() < 1e-9, "{loss} vs {expected}");
        // dL/db2 = mean(p − y).
        assert!((f64::from(grad[5]) - (p - 0.75)).abs() < 1e-6);
        assert_eq!(grad[4], 0.0, "act(0·x + 0) = 0 contributes nothing to dL/dw2");
    }

    /// Labelled samples of "valid inside the ball of `radius` (in scaled units)".
    fn ball(n: usize, radius: f32, rng: &mut SampleRng) -> Vec<Labelled> {
        (0..n)
            .map(|_| {
                let st = uniform_cube(rng);
                let r = Discriminator::input(st).iter().map(|v| v * v).sum::<f32>().sqrt();
                Labelled { st, valid: r < radius }
            })
            .collect()
    }

    fn config(hidden: usize) -> TrainConfig {
        TrainConfig {
            hidden,
            activation: Activation::Tanh,
            learning_rate: 1e-2,
            final_lr_fraction: 1.0,
            batch: 64,
            max_epochs: 8,
            patience: Some(3),
        }
    }

    #[test]
    fn learns_a_ball_and_is_deterministic() {
        let mut rng = rng(1);
        let samples = ball(12_000, 0.9, &mut rng);
        let (train_part, validation) = samples.split_at(9_000);
        let set = TrainingSet::new(train_part);
        assert_eq!(set.len(), 9_000);
        let a = train(&config(8), &set, validation, &mut joint_limits::sampling::rng(5));
        // Always "invalid" would score 62 %.
        assert!(a.validation.accuracy > 90.0, "{:?}", a.validation);
        assert!(a.best_epoch >= 1 && a.best_epoch <= a.epochs && a.epochs <= 8);
        let again = evaluate(&a.discriminator, validation);
        assert_eq!(again, a.validation, "the kept weights are those scored");
        assert!((again.accuracy + again.false_positive + again.false_negative - 100.0).abs() < 1e-3);
        let b = train(&config(8), &set, validation, &mut joint_limits::sampling::rng(5));
        assert_eq!(a.discriminator, b.discriminator);
        let c = train(&config(8), &set, validation, &mut joint_limits::sampling::rng(6));
        assert_ne!(a.discriminator, c.discriminator);
    }

    #[test]
    fn batches_hold_both_classes_equally() {
        // 10 % valid: unbalanced batches would learn "always invalid" (90 % accuracy) first;
        // balanced ones must judge the valid samples too.
        let mut rng = rng(2);
        let samples: Vec<Labelled> = ball(20_000, 0.6, &mut rng);
        let frac = samples.iter().filter(|l| l.valid).count() as f32 / samples.len() as f32;
        assert!((0.08..0.15).contains(&frac), "{frac}");
        let set = TrainingSet::new(&samples[..16_000]);
        let t = train(&config(8), &set, &samples[16_000..], &mut joint_limits::sampling::rng(1));
        let valid_only: Vec<Labelled> = samples[16_000..].iter().copied().filter(|l| l.valid).collect();
        assert!(evaluate(&t.discriminator, &valid_only).accuracy > 90.0);
    }

    #[test]
    fn evaluate_counts_each_kind_of_error() {
        // Valid iff s1 > 0.
        let d = Discriminator::new(DiscriminatorWeights {
            activation: Activation::Relu,
            w1: vec![10.0, 0.0, 0.0],
            b1: vec![0.0],
            w2: vec![1.0],
            b2: -0.01,
        })
        .unwrap();
        let at = |s1: f32, valid| Labelled { st: SwingTwist::new(s1, 0.0, 0.0), valid };
        let c = evaluate(&d, &[at(1.0, true), at(-1.0, false), at(-1.0, true), at(1.0, false), at(2.0, true)]);
        assert_eq!(c, Confusion { accuracy: 60.0, false_positive: 20.0, false_negative: 20.0 });
        assert_eq!(evaluate(&d, &[]), Confusion::default());
    }
}
