use super::*;
use crate::bins::Grid;
use crate::discriminator::{Activation, Discriminator, DiscriminatorWeights};
use crate::limit_set::LimitSet;
use crate::limits::{Metrics, Provenance};
use crate::lookup_map::LookupMapBuilder;
use crate::skeleton::Skeleton;
use glam::{DQuat, DVec3};
use rand::{RngExt, SeedableRng};
use std::f32::consts::PI;

fn rng(seed: u64) -> rand_pcg::Pcg64Mcg {
    rand_pcg::Pcg64Mcg::seed_from_u64(seed)
}

fn shipped() -> LimitSet {
    LimitSet::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/h36m/paper")).expect("the shipped limits")
}

/// A rotation uniform on SO(3).
fn so3(rng: &mut rand_pcg::Pcg64Mcg) -> Quat {
    let (u1, u2, u3): (f32, f32, f32) = (rng.random(), rng.random(), rng.random());
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    let t = std::f32::consts::TAU;
    Quat::from_xyzw(a * (t * u2).sin(), a * (t * u2).cos(), b * (t * u3).sin(), b * (t * u3).cos())
}

fn dquat(q: Quat) -> DQuat {
    DQuat::from_xyzw(f64::from(q.x), f64::from(q.y), f64::from(q.z), f64::from(q.w)).normalize()
}

fn swing_d(s1: f64, s2: f64) -> DQuat {
    DQuat::from_scaled_axis(DVec3::new(s1, 0.0, s2))
}

/// The distance to the best cell candidate by brute force over every cell, in f64, without
/// nudges: the query's swing clamped into the bin's rectangle (pulled onto the disk's rim if
/// it lies beyond), the best twist for that swing clamped circularly into the interval.
/// Returns the distance and whether the winning bin reaches within `PROJECTION_RIM` of the rim.
fn brute_force(map: &LookupMap, q: Quat, comp: Composition) -> (f64, bool) {
    let grid = map.grid();
    let qd = dquat(q);
    let st = SwingTwist::from_quat(q, comp).unwrap();
    let (s1, s2) = (f64::from(st.s1), f64::from(st.s2));
    let pi = std::f64::consts::PI;
    let mut best = (f64::INFINITY, false);
    for (b, ivs) in map.valid_bins() {
        let (i1, i2) = grid.axes_of(b);
        let (c1, c2) = grid.corner_deg(i1, i2);
        let (w1, w2) = grid.size_deg(i1, i2);
        let (a1, a2) = (f64::from(c1).to_radians(), f64::from(c2).to_radians());
        let (b1, b2) = (a1 + f64::from(w1).to_radians(), a2 + f64::from(w2).to_radians());
        let (mut x, mut z) = (s1.clamp(a1, b1), s2.clamp(a2, b2));
        if b1 - a1 < f64::from(PROJECTION_MIN_WIDTH) || b2 - a2 < f64::from(PROJECTION_MIN_WIDTH) {
            continue;
        }
        if x.hypot(z) > pi {
            let (p1, p2) = (0f64.clamp(a1, b1), 0f64.clamp(a2, b2));
            if p1.hypot(p2) > pi {
                continue;
            }
            let (d1, d2) = (x - p1, z - p2);
            let (a, bb, c) = (d1 * d1 + d2 * d2, p1 * d1 + p2 * d2, p1 * p1 + p2 * p2 - pi * pi);
            let t = (-bb + (bb * bb - a * c).sqrt()) / a;
            (x, z) = (p1 + t * d1, p2 + t * d2);
        }
        let s = swing_d(x, z);
        let p = match comp {
            Composition::Intrinsic => s.conjugate() * qd,
            Composition::PaperLiteral => qd * s.conjugate(),
        };
        // q and −q: the twist of p with p_w ≥ 0 lies in [−π, π].
        let p = if p.w < 0.0 { -p } else { p };
        let tau_star = 2.0 * p.y.atan2(p.w);
        let far = a1.abs().max(b1.abs()).hypot(a2.abs().max(b2.abs()));
        for &[lo, hi] in ivs {
            let (lo, hi) = (f64::from(lo.max(-PI)), f64::from(hi.min(PI)));
            if hi - lo < f64::from(PROJECTION_MIN_WIDTH) {
                continue;
            }
            let circ = |t: f64| {
                let d = (t - tau_star).rem_euclid(2.0 * pi);
                d.min(2.0 * pi - d)
            };
            let tau = if (lo..=hi).contains(&tau_star) {
                tau_star
            } else if circ(lo) <= circ(hi) {
                lo
            } else {
                hi
            };
            let t = DQuat::from_rotation_y(tau);
            let cand = match comp {
                Composition::Intrinsic => s * t,
                Composition::PaperLiteral => t * s,
            };
            let d = 2.0 * qd.dot(cand).abs().min(1.0).acos();
            if d < best.0 {
                best = (d, far > f64::from(PI - PROJECTION_RIM));
            }
        }
    }
    best
}

/// The brute force's tolerance: the nudges move a candidate by at most
/// `√2·EDGE` in swing and `EDGE` in twist, i.e. by `(√2 + 1)·EDGE ≈ 1.2·10⁻⁴` rad (the exponential
/// map is 1-Lipschitz), `PROJECTION_RIM` more in a rim bin; `f32` arithmetic adds under 2·10⁻⁵.
fn tolerance(rim: bool) -> f64 {
    let nudge = (std::f64::consts::SQRT_2 + 1.0) * f64::from(PROJECTION_EDGE) + 2e-5;
    if rim { nudge + f64::from(PROJECTION_RIM) } else { nudge }
}

fn check_against_brute_force(map: &LookupMap, q: Quat, comp: Composition) -> f32 {
    let p = map.project(q, comp).unwrap();
    let st = SwingTwist::from_quat(p.rotation, comp).unwrap();
    assert!(map.is_valid(st), "{q} → {} = {st:?} is not valid", p.rotation);
    assert!(p.rotation.dot(q) >= 0.0, "the input's hemisphere");
    assert!((p.rotation.length() - 1.0).abs() < 1e-5);
    assert!((p.angle - angle_between_rotations(q.normalize(), p.rotation)).abs() < 1e-6);
    let (brute, rim) = brute_force(map, q, comp);
    let got = f64::from(p.angle);
    assert!(
        (got - brute).abs() <= tolerance(rim),
        "{q}: projection moved {got:.6} rad, the best cell is {brute:.6} rad away (rim {rim})"
    );
    p.angle
}

#[test]
fn shipped_maps_project_onto_valid_rotations_no_farther_than_the_brute_force() {
    let set = shipped();
    let mut rng = rng(11);
    let mut worst = 0.0f32;
    for model in set.models() {
        let map = model.map();
        let mut invalid = 0;
        while invalid < 24 {
            let st = if invalid % 2 == 0 {
                crate::sampling::near_boundary(map, &mut rng).unwrap()
            } else {
                SwingTwist::from_unit_quat(so3(&mut rng), Composition::Intrinsic)
            };
            if map.is_valid(st) {
                continue;
            }
            invalid += 1;
            worst =
                worst.max(check_against_brute_force(map, st.to_quat(Composition::Intrinsic), Composition::Intrinsic));
        }
    }
    assert!(worst > 0.1, "far queries were tried: {worst}");
}

#[test]
fn valid_rotations_are_returned_unchanged() {
    let set = shipped();
    for m in set.models() {
        let q = m.map().typical().to_quat(Composition::Intrinsic);
        for input in [q, -q * 3.0] {
            let p = m.map().project(input, Composition::Intrinsic).unwrap();
            assert_eq!(p, Projection { rotation: input, angle: 0.0, outcome: Outcome::Unchanged }, "{}", m.joint());
            assert!(!p.moved());
        }
        let local = m.map().typical().to_quat_in_frame(m.frame(), m.composition());
        for judge in [Judge::Map, Judge::Discriminator] {
            let p = m.project(local, judge).unwrap();
            if m.is_valid(local) || judge == Judge::Map {
                assert_eq!(
                    (p.rotation, p.angle, p.outcome),
                    (local, 0.0, Outcome::Unchanged),
                    "{} {judge:?}",
                    m.joint()
                );
            }
        }
    }
}

/// A map whose bins cover swings `s1 ∈ [a1, b1)°, s2 ∈ [a2, b2)°` (1° bins, unsmoothed edges
/// inside) with twists `[lo, hi]`° everywhere.
fn block_map(s1: (i32, i32), s2: (i32, i32), tau: (f32, f32)) -> LookupMap {
    let mut b = LookupMapBuilder::new(Grid::PAPER);
    for i in s1.0..s1.1 {
        for k in s2.0..s2.1 {
            for t in [tau.0, tau.1] {
                b.add(SwingTwist::from_degrees(i as f32 + 0.5, k as f32 + 0.5, t));
            }
        }
    }
    b.build()
}

#[test]
fn the_twist_wraps_at_pi() {
    let map = block_map((-5, 5), (-5, 5), (160.0, 180.0));
    let [_, hi] = map.twist_intervals(0.0, 0.0)[0];
    assert!((hi - PI).abs() < 1e-5, "{hi}");
    // τ = −178°, the same twist as 182°: 2° past the interval's end at 180°, not 338° before
    // its start at 160°.
    let q = SwingTwist::from_degrees(0.5, 0.5, -178.0).to_quat(Composition::Intrinsic);
    let p = map.project(q, Composition::Intrinsic).unwrap();
    assert!((p.angle.to_degrees() - 2.0).abs() < 0.01, "moved {}°", p.angle.to_degrees());
    let st = SwingTwist::from_quat(p.rotation, Composition::Intrinsic).unwrap();
    assert!(st.tau.abs() > 179.9f32.to_radians() && map.is_valid(st), "{st:?}");
    check_against_brute_force(&map, q, Composition::Intrinsic);
    // And the other way: an interval starting at −180° reached from just below +180°.
    let map = block_map((-5, 5), (-5, 5), (-180.0, -150.0));
    let q = SwingTwist::from_degrees(0.5, 0.5, 177.0).to_quat(Composition::Intrinsic);
    let p = map.project(q, Composition::Intrinsic).unwrap();
    assert!((p.angle.to_degrees() - 3.0).abs() < 0.01, "moved {}°", p.angle.to_degrees());
}

#[test]
fn swings_near_pi_project_onto_the_rim_bins() {
    // Bins along the rim of the swing disk about +x and about +z.
    let map = block_map((170, 180), (-3, 3), (-20.0, 20.0));
    let mut rng = rng(5);
    for k in 0..200 {
        let q = match k {
            // A swing of exactly π about x (twist undefined), about z, and about their diagonal.
            0 => Quat::from_xyzw(1.0, 0.0, 0.0, 0.0),
            1 => Quat::from_xyzw(0.0, 0.0, 1.0, 0.0),
            2 => Quat::from_xyzw(std::f32::consts::FRAC_1_SQRT_2, 0.0, std::f32::consts::FRAC_1_SQRT_2, 0.0),
            _ => {
                let theta = rng.random_range(3.0..PI);
                let phi = rng.random_range(-PI..PI);
                SwingTwist::new(theta * phi.cos(), theta * phi.sin(), rng.random_range(-PI..PI))
                    .to_quat(Composition::Intrinsic)
            }
        };
        check_against_brute_force(&map, q, Composition::Intrinsic);
    }
}

#[test]
fn q_and_minus_q_project_to_one_rotation_in_each_ones_hemisphere() {
    let set = shipped();
    let map = set.models().find(|m| m.joint() == "LeftArm").unwrap().map();
    let mut rng = rng(3);
    for _ in 0..100 {
        let q = so3(&mut rng);
        let (a, b) =
            (map.project(q, Composition::Intrinsic).unwrap(), map.project(-q, Composition::Intrinsic).unwrap());
        assert!(a.rotation.dot(b.rotation).abs() > 1.0 - 1e-6, "{} vs {}", a.rotation, b.rotation);
        assert!(a.rotation.dot(q) >= 0.0 && b.rotation.dot(-q) >= 0.0);
        assert!((a.angle - b.angle).abs() < 1e-6 && a.outcome == b.outcome);
    }
}

#[test]
fn the_paper_literal_composition_projects_in_its_own_chart() {
    // The same map read in the literal chart is another region of SO(3).
    let map = block_map((-30, 10), (0, 25), (-40.0, 10.0));
    let mut rng = rng(9);
    let mut moved = 0;
    for _ in 0..150 {
        let q = so3(&mut rng);
        if !map.is_valid(SwingTwist::from_quat(q, Composition::PaperLiteral).unwrap()) {
            check_against_brute_force(&map, q, Composition::PaperLiteral);
            moved += 1;
        }
    }
    assert!(moved > 100);
}

#[test]
fn bad_input_and_empty_maps_are_errors() {
    let map = block_map((0, 3), (0, 3), (0.0, 10.0));
    for q in [Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0), Quat::from_xyzw(0.0, 0.0, 0.0, 0.0)] {
        assert!(matches!(map.project(q, Composition::Intrinsic), Err(ProjectError::NotARotation(_))));
    }
    let empty = LookupMapBuilder::new(Grid::PAPER).build();
    assert_eq!(empty.project(Quat::IDENTITY, Composition::Intrinsic), Err(ProjectError::EmptyLimits));
    assert!(ProjectError::EmptyLimits.to_string().contains("accept no rotation"));
}

/// The shipped model of `name`.
fn model(set: &LimitSet, name: &str) -> JointModel {
    set.models().find(|m| m.joint() == name).unwrap().clone()
}

#[test]
fn the_discriminator_projection_is_accepted_by_the_network_and_no_farther_than_the_map() {
    let set = shipped();
    let mut rng = rng(21);
    let mut outcomes = [0usize; 3];
    for m in set.models() {
        let d = m.discriminator().unwrap();
        let mut tried = 0;
        while tried < 25 {
            let st = if tried % 2 == 0 {
                crate::sampling::near_boundary(m.map(), &mut rng).unwrap()
            } else {
                SwingTwist::from_unit_quat(so3(&mut rng), Composition::Intrinsic)
            };
            let local = st.to_quat_in_frame(m.frame(), m.composition());
            if m.is_valid(local) {
                continue;
            }
            tried += 1;
            let p = m.project(local, Judge::Discriminator).unwrap();
            let map_answer = m.project(local, Judge::Map).unwrap();
            let got = m.swing_twist(p.rotation).unwrap();
            match p.outcome {
                Outcome::Projected => {
                    outcomes[0] += 1;
                    assert!(d.is_valid(got), "{}: {got:?} has logit {}", m.joint(), d.logit(got));
                    // Along the geodesic to the map's answer, or from a Newton step beyond it.
                    if d.is_valid(m.swing_twist(map_answer.rotation).unwrap()) {
                        assert!(
                            p.angle <= map_answer.angle + 1e-5,
                            "{}: {} > {}",
                            m.joint(),
                            p.angle,
                            map_answer.angle
                        );
                    }
                }
                Outcome::MapOnly => {
                    outcomes[1] += 1;
                    assert!(m.map().is_valid(got));
                    assert_eq!(p.rotation, map_answer.rotation);
                }
                Outcome::Unchanged => outcomes[2] += 1,
            }
            assert!(p.rotation.dot(local) >= 0.0);
        }
    }
    eprintln!("discriminator projections: {} projected, {} map only", outcomes[0], outcomes[1]);
    assert_eq!(outcomes[2], 0, "every query was invalid");
    assert!(outcomes[0] > 9 * outcomes[1], "{outcomes:?}");
}

#[test]
fn a_network_that_accepts_nothing_falls_back_to_the_map_and_says_so() {
    let set = shipped();
    let m = model(&set, "RightUpLeg");
    let never =
        DiscriminatorWeights { activation: Activation::Tanh, w1: vec![0.0; 3], b1: vec![0.0], w2: vec![0.0], b2: -5.0 };
    let m = m.with_discriminator(Discriminator::new(never).unwrap(), Metrics::default(), Provenance::default());
    let local = SwingTwist::from_degrees(150.0, 0.0, 0.0).to_quat_in_frame(m.frame(), m.composition());
    let p = m.project(local, Judge::Discriminator).unwrap();
    assert_eq!(p.outcome, Outcome::MapOnly);
    assert!(m.map().is_valid(m.swing_twist(p.rotation).unwrap()));
    assert_eq!(p.rotation, m.project(local, Judge::Map).unwrap().rotation);
}

/// The logit of `local` through an f64 decomposition and network: the reference the analytic
/// gradient is checked against.
fn logit_f64(m: &JointModel, local: DQuat) -> f64 {
    let a = m.frame().align();
    let a = DQuat::from_xyzw(f64::from(a.x), f64::from(a.y), f64::from(a.z), f64::from(a.w));
    let mut q = a.conjugate() * local * a;
    if q.w < 0.0 {
        q = -q;
    }
    let sign = f64::from(m.composition().sign());
    let (c, n) = (q.w.hypot(q.y), q.x.hypot(q.z));
    let (sx, sz) = (q.w * q.x + sign * q.y * q.z, q.w * q.z - sign * q.y * q.x);
    let k = 2.0 * n.atan2(c) / (n * c);
    let x = [k * sx, k * sz, 2.0 * q.y.atan2(q.w)].map(|v| v / std::f64::consts::PI);
    let w = m.discriminator().unwrap().weights();
    let mut z = f64::from(w.b2);
    for u in 0..w.b1.len() {
        let act = f64::from(w.b1[u]) + (0..3).map(|i| f64::from(w.w1[3 * u + i]) * x[i]).sum::<f64>();
        z += f64::from(w.w2[u]) * act.tanh();
    }
    z
}

#[test]
fn the_score_gradient_matches_finite_differences_along_right_perturbations() {
    let set = shipped();
    let mut rng = rng(31);
    for m in set.models() {
        for _ in 0..30 {
            let st = crate::sampling::near_boundary(m.map(), &mut rng).unwrap();
            let local = st.to_quat_in_frame(m.frame(), m.composition());
            let s = m.score(local).unwrap();
            let ld = dquat(local);
            let z0 = logit_f64(m, ld);
            assert!((f64::from(s.logit) - z0).abs() < 1e-3 * (1.0 + z0.abs()), "{}: {} vs {z0}", m.joint(), s.logit);
            let h = 1e-6;
            let g = s.d_rotation;
            for (i, axis) in [DVec3::X, DVec3::Y, DVec3::Z].into_iter().enumerate() {
                let right = |e: f64| logit_f64(m, ld * DQuat::from_scaled_axis(axis * e));
                let fd = (right(h) - right(-h)) / (2.0 * h);
                assert!(
                    (f64::from(g[i]) - fd).abs() < 2e-3 * (1.0 + fd.abs()),
                    "{} ∂ω{i}: {} vs {fd}",
                    m.joint(),
                    g[i]
                );
                // The same perturbation on the left, in the parent's frame: R(q)·g.
                let left = |e: f64| logit_f64(m, DQuat::from_scaled_axis(axis * e) * ld);
                let fd_left = (left(h) - left(-h)) / (2.0 * h);
                let g_left = local.normalize() * g;
                assert!((f64::from(g_left[i]) - fd_left).abs() < 2e-3 * (1.0 + fd_left.abs()));
            }
            // And by the maps: ∂z/∂(s1, s2, τ) against a step in each, through the f64 network.
            let w = m.discriminator().unwrap().weights();
            let net = |p: [f64; 3]| {
                let x = p.map(|v| v / std::f64::consts::PI);
                let mut z = f64::from(w.b2);
                for u in 0..w.b1.len() {
                    let a = f64::from(w.b1[u]) + (0..3).map(|k| f64::from(w.w1[3 * u + k]) * x[k]).sum::<f64>();
                    z += f64::from(w.w2[u]) * a.tanh();
                }
                z
            };
            for i in 0..3 {
                let (mut up, mut down) = (st.to_array().map(f64::from), st.to_array().map(f64::from));
                up[i] += 1e-6;
                down[i] -= 1e-6;
                let fd = (net(up) - net(down)) / 2e-6;
                assert!((f64::from(s.d_swing_twist[i]) - fd).abs() < 1e-3 * (1.0 + fd.abs()));
            }
            // The prior's terms.
            let p = 1.0 / (1.0 + (-z0).exp());
            assert!((f64::from(s.log_probability()) - p.ln()).abs() < 1e-3 * (1.0 + p.ln().abs()));
            assert!((s.log_probability_gradient() - g * (1.0 - p as f32)).length() < 1e-3 * (1.0 + g.length()));
        }
    }
    // No score without a network, for a NaN, and at a swing of π.
    let plain = JointModel::from_map(
        model(&set, "Head").spec().clone(),
        model(&set, "Head").map().clone(),
        Provenance::default(),
    );
    assert!(plain.score(Quat::IDENTITY).is_none());
    let head = model(&set, "Head");
    assert!(head.score(Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0)).is_none());
    assert!(head.score(Quat::from_xyzw(1.0, 0.0, 0.0, 0.0)).is_none());
}

#[test]
fn the_scores_jacobian_takes_q_and_minus_q_alike_at_a_twist_of_pi() {
    // qs = 0 exactly: the sign of a zero must not choose between τ = π and τ = −π.
    for q in [Quat::from_xyzw(0.0, 1.0, 0.0, 0.0), Quat::from_xyzw(0.3, -0.8, 0.2, 0.0).normalize()] {
        for sign in [1.0, -1.0] {
            let bits = |q: Quat| {
                let (st, j) = swing_twist_jacobian(q, sign).unwrap();
                (st.map(f32::to_bits), j.map(|row| row.map(f32::to_bits)))
            };
            assert_eq!(bits(q), bits(-q), "{q} (sign {sign})");
        }
    }
}

#[test]
fn a_score_does_not_depend_on_the_quaternions_length_or_sign() {
    // Scores take the quaternion scaled by a power of two near unit length, not normalised.
    // Left at its length, 3·10³⁸ (which `measured` scales to 4·10¹⁸) gives a NaN gradient.
    let set = shipped();
    let mut rng = rng(32);
    let scales = [1.5e-10, 3e-5, 0.71, 1.0 + f32::EPSILON, 1.9, 5e3, 3e19, -3e30, 3e38];
    let mut compared = 0;
    for m in set.models() {
        for _ in 0..20 {
            let st = crate::sampling::near_boundary(m.map(), &mut rng).unwrap();
            let q = st.to_quat_in_frame(m.frame(), m.composition()).normalize();
            let s = m.score(q).unwrap();
            for scale in scales {
                let t = m.score(q * scale).unwrap();
                // Rounding: 3·10⁻⁵ at worst here, 5·10⁻⁵ when scores normalised the quaternion.
                let close = |a: f32, b: f32| (a - b).abs() <= 1e-4 * (1.0 + a.abs());
                assert!(close(s.logit, t.logit), "{} ×{scale}: {} vs {}", m.joint(), s.logit, t.logit);
                for i in 0..3 {
                    assert!(close(s.d_swing_twist[i], t.d_swing_twist[i]), "{} ×{scale} ∂{i}", m.joint());
                    assert!(
                        close(s.d_rotation[i], t.d_rotation[i]),
                        "{} ×{scale} ∂ω{i}: {} vs {}",
                        m.joint(),
                        s.d_rotation[i],
                        t.d_rotation[i]
                    );
                }
                compared += 1;
            }
        }
        // Near a swing of π (|(q_w, q_y)| in the joint frame from 10⁻³ to 0.3 of the length),
        // where the Jacobian's powers of 1/|(q_w, q_y)| are largest and its rounding worst.
        for _ in 0..50 {
            let axis = Vec3::new(rng.random_range(-1.0..1.0), 0.0, rng.random_range(-1.0..1.0)).normalize();
            let c = 10f32.powf(rng.random_range(-2.9..-0.5));
            let in_joint = Quat::from_xyzw(axis.x, rng.random_range(-c..c), axis.z, c).normalize();
            let q = m.frame().from_joint(in_joint);
            let s = m.score(q).unwrap();
            for scale in scales {
                let t = m.score(q * scale).unwrap();
                assert!(t.logit.is_finite() && t.d_rotation.is_finite(), "{} {q} ×{scale}: {t:?}", m.joint());
                assert!((t.d_rotation - s.d_rotation).length() < 0.05 * (1.0 + s.d_rotation.length()), "{t:?} {s:?}");
            }
        }
    }
    assert_eq!(compared, set.models().count() * 20 * scales.len());
}

#[test]
fn whole_poses_project_every_bound_joint_without_allocating() {
    let set = shipped();
    let skeleton = Skeleton::h36m();
    let bound = set.bind(&skeleton).unwrap();
    let mut rng = rng(41);
    let mut out = PoseProjection::default();
    let mut capacity = None;
    for round in 0..20 {
        let mut pose = vec![Quat::IDENTITY; skeleton.len()];
        for joint in bound.joints() {
            let m = joint.model();
            pose[joint.index()] = if round % 3 == 0 {
                m.map().typical().to_quat_in_frame(m.frame(), m.composition())
            } else {
                crate::sampling::near_boundary(m.map(), &mut rng).unwrap().to_quat_in_frame(m.frame(), m.composition())
            };
        }
        pose[0] = so3(&mut rng);
        for judge in [Judge::Map, Judge::Discriminator] {
            bound.project_into(&pose, judge, &mut out);
            assert_eq!(out.rotations().len(), skeleton.len());
            assert_eq!(out.joints().len(), 14);
            assert_eq!(out.rotations()[0], pose[0], "unbound joints are copied");
            for jp in out.joints() {
                let m = bound.model_of(jp.joint).unwrap();
                let single = m.project(pose[jp.joint], judge).unwrap();
                assert_eq!(jp.result, Ok(single));
                assert_eq!(out.rotations()[jp.joint], single.rotation);
                let valid = match judge {
                    Judge::Map => m.map().is_valid(m.swing_twist(single.rotation).unwrap()),
                    Judge::Discriminator => single.outcome == Outcome::MapOnly || m.is_valid(single.rotation),
                };
                assert!(valid, "{} {judge:?}", m.joint());
                assert_eq!(jp.moved(), single.moved());
            }
            if let Some((j, a)) = out.largest() {
                assert!(out.moved().all(|m| m.angle() <= a) && out.moved().any(|m| m.joint == j));
            } else {
                assert_eq!(out.moved().count(), 0);
            }
            let caps = (out.rotations.capacity(), out.joints.capacity());
            assert_eq!(*capacity.get_or_insert(caps), caps, "the buffers are reused");
        }
    }
    // A NaN joint is reported and left as it was.
    let mut pose = vec![Quat::IDENTITY; skeleton.len()];
    let arm = skeleton.index_of("LeftArm").unwrap();
    pose[arm] = Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0);
    bound.project_into(&pose, Judge::Map, &mut out);
    let failed: Vec<usize> = out.failed().map(|j| j.joint).collect();
    assert_eq!(failed, [arm]);
    assert!(out.rotations()[arm].x.is_nan());
}

/// A finite quaternion whose squared length overflows `f32` names the same rotation: every
/// path judges, scores and projects it as its unit copy (it used to decompose to NaN).
#[test]
fn overlong_quaternions_are_the_rotations_they_name() {
    let set = shipped();
    let skeleton = Skeleton::h36m();
    let bound = set.bind(&skeleton).unwrap();
    let mut rng = rng(43);
    let mut pose = vec![Quat::IDENTITY; skeleton.len()];
    for joint in bound.joints() {
        let m = joint.model();
        pose[joint.index()] =
            crate::sampling::near_boundary(m.map(), &mut rng).unwrap().to_quat_in_frame(m.frame(), m.composition());
    }
    let long: Vec<Quat> = pose.iter().map(|&q| q * 3e30).collect();
    let (a, b) = (bound.judge(&pose), bound.judge(&long));
    for (x, y) in a.joints().iter().zip(b.joints()) {
        let (sx, sy) = (x.st.unwrap(), y.st.expect("an overlong quaternion is decomposed"));
        assert!((sx.s1 - sy.s1).abs() + (sx.s2 - sy.s2).abs() + (sx.tau - sy.tau).abs() < 1e-5, "{sx:?} {sy:?}");
        assert_eq!((x.map_valid, x.probability.is_some()), (y.map_valid, y.probability.is_some()));
    }
    for judge in [Judge::Map, Judge::Discriminator] {
        for joint in bound.joints() {
            let m = joint.model();
            let (q, l) = (pose[joint.index()], long[joint.index()]);
            let (p, pl) = (m.project(q, judge).unwrap(), m.project(l, judge).unwrap());
            assert_eq!(p.outcome, pl.outcome, "{}", m.joint());
            if p.outcome == Outcome::Unchanged {
                assert_eq!(pl.rotation, l, "returned as given");
            } else {
                assert!((p.angle - pl.angle).abs() < 1e-4 && angle_between_rotations(p.rotation, pl.rotation) < 1e-4);
            }
            let (s, sl) = (m.score(q).unwrap(), m.score(l).unwrap());
            assert!((s.logit - sl.logit).abs() < 1e-4, "{} {} {}", m.joint(), s.logit, sl.logit);
        }
    }
}
