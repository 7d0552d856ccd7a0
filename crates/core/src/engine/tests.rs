use super::*;
use crate::projection::Outcome;
use crate::sampling::{near_boundary, rng, uniform_so3};
use crate::skeleton::Joint;
use crate::swing_twist::{Composition, SwingTwist};
use glam::Vec4;
use std::f32::consts::FRAC_PI_2;

fn shipped() -> LimitSet {
    LimitSet::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/h36m/paper")).expect("the shipped limits")
}

/// A re-axed copy of the Human3.6M skeleton: the engine's world is the reference's turned by
/// `world`, every joint's engine frame is the reference's turned by a random `X_j`, and with
/// `a_pose` the arms, legs and spine rest swung (shoulders and upper arms down by 100° and 60°).
/// Returns the engine skeleton and the `X_j`.
pub(crate) fn re_axed(world: Quat, a_pose: bool, seed: u64) -> (EngineSkeleton, Vec<Quat>) {
    re_axed_resting(world, seed, |name| {
        if !a_pose {
            return (0.0, 0.0);
        }
        match name {
            "LeftShoulder" => (0.0, 100.0),
            "RightShoulder" => (0.0, -100.0),
            "LeftArm" => (20.0, 60.0),
            "RightArm" => (20.0, -60.0),
            "Spine" => (8.0, 0.0),
            "LeftUpLeg" => (0.0, 6.0),
            "RightUpLeg" => (0.0, -6.0),
            _ => (0.0, 0.0),
        }
    })
}

/// [`re_axed`] with the rest pose's swing of each joint, in degrees in its frame, by name.
fn re_axed_resting(world: Quat, seed: u64, swing_deg: impl Fn(&str) -> (f32, f32)) -> (EngineSkeleton, Vec<Quat>) {
    let s = Skeleton::h36m();
    let mut rng = rng(seed);
    let x: Vec<Quat> = (0..s.len()).map(|_| uniform_so3(&mut rng).to_quat(Composition::Intrinsic)).collect();
    let mut g_ref = vec![Quat::IDENTITY; s.len()];
    for (k, joint) in s.joints().iter().enumerate() {
        let (a, b) = swing_deg(&joint.name);
        let rest = SwingTwist::from_degrees(a, b, 0.0).to_quat_in_frame(s.joint_frame(k), Composition::Intrinsic);
        g_ref[k] = joint.parent.map_or(Quat::IDENTITY, |p| g_ref[p]) * rest;
    }
    let b: Vec<Quat> = (0..s.len()).map(|k| (world * g_ref[k] * x[k]).normalize()).collect();
    let joints = s
        .joints()
        .iter()
        .enumerate()
        .map(|(k, joint)| match joint.parent {
            Some(p) => EngineJoint {
                name: joint.name.clone(),
                parent: Some(p),
                offset: x[p].conjugate() * joint.offset,
                rest: b[p].conjugate() * b[k],
                end: None,
            },
            None => EngineJoint { name: joint.name.clone(), parent: None, offset: Vec3::ZERO, rest: b[k], end: None },
        })
        .collect();
    (EngineSkeleton::new(joints).unwrap(), x)
}

/// The reference pose `q` as the re-axed engine holds it: `e_j = X_p⁻¹·q_j·X_j`.
pub(crate) fn engine_pose(s: &Skeleton, world: Quat, x: &[Quat], q: &[Quat]) -> Vec<Quat> {
    s.joints()
        .iter()
        .enumerate()
        .map(|(k, j)| match j.parent {
            Some(p) => x[p].conjugate() * q[k] * x[k],
            None => world * q[k] * x[k],
        })
        .collect()
}

#[test]
fn a_re_axed_z_up_a_pose_skeleton_gets_the_verdicts_of_the_original() {
    let set = shipped();
    let s = Skeleton::h36m();
    let bound = set.bind(&s).unwrap();
    let mut rng = rng(17);
    for (world, a_pose) in
        [(Quat::IDENTITY, false), (Quat::from_rotation_x(FRAC_PI_2), true), (Quat::from_rotation_z(0.7), true)]
    {
        let (engine, x) = re_axed(world, a_pose, 5);
        let binding = EngineBinding::new(&set, &s, &engine, world).unwrap();
        assert_eq!(binding.engine_len(), s.len());
        let (mut scratch, mut v_engine, mut v_ref) = (Vec::new(), PoseVerdict::default(), PoseVerdict::default());
        let mut moved = 0;
        for _ in 0..200 {
            let mut q = vec![Quat::IDENTITY; s.len()];
            for j in bound.joints() {
                let m = j.model();
                q[j.index()] = near_boundary(m.map(), &mut rng).unwrap().to_quat_in_frame(m.frame(), m.composition());
            }
            let e = engine_pose(&s, world, &x, &q);
            for j in bound.joints() {
                let back = binding.to_limits(j.index(), e[j.index()]).unwrap();
                assert!(back.dot(q[j.index()]).abs() > 1.0 - 1e-6, "{}: {back} vs {}", j.name(), q[j.index()]);
            }
            binding.judge_into(&e, Judge::Discriminator, &mut scratch, &mut v_engine);
            bound.judge_into(&q, Judge::Discriminator, &mut v_ref);
            for (a, b) in v_engine.joints().iter().zip(v_ref.joints()) {
                assert_eq!(a.joint, b.joint);
                // Within a degree of a swing of π the maps jump (the twist is undefined there), and
                // at a twist of ±π one rotation has two twists: rounding decides which side a
                // rotation falls, and the map and network judge the two sides apart.
                let st = b.st.unwrap();
                if st.swing_angle() > std::f32::consts::PI - 0.02 || st.tau.abs() > std::f32::consts::PI - 1e-3 {
                    continue;
                }
                let (pa, pb) = (a.probability.unwrap(), b.probability.unwrap());
                assert!((pa - pb).abs() < 1e-3, "joint {}: p = {pa} vs {pb} ({:?} vs {st:?})", a.joint, a.st);
                if (pb - 0.5).abs() > 1e-3 {
                    assert_eq!(a.is_valid(), b.is_valid());
                }
            }
            // Projections agree too, in the engine's terms.
            let mut out = EngineProjection::default();
            binding.project_into(&e, Judge::Map, &mut out);
            let mut reference = PoseProjection::default();
            bound.project_into(&q, Judge::Map, &mut reference);
            for (jp, rp) in out.limits().joints().iter().zip(reference.joints()) {
                if jp.moved() != rp.moved() {
                    continue; // a rotation within rounding of a bin edge
                }
                // The same distance moved, to within the nudges into a cell (two cells may tie
                // within rounding), onto the limits.
                let got = binding.to_limits(jp.joint, out.rotations()[jp.joint]).unwrap();
                assert!((jp.angle() - rp.angle()).abs() < 2e-3, "{} vs {}", jp.angle(), rp.angle());
                let m = bound.model_of(jp.joint).unwrap();
                assert!(m.map().is_valid(m.swing_twist(got).unwrap()) || jp.angle() < 1e-4);
                assert!(out.rotations()[jp.joint].dot(e[jp.joint]) >= 0.0);
                moved += usize::from(jp.moved());
            }
        }
        assert!(moved > 100, "{moved}");
    }
}

#[test]
fn an_engine_whose_bones_rest_a_hair_off_the_references_converts_exactly() {
    // Rest swings of 0.01° to 0.08° (1.7·10⁻⁴ to 1.4·10⁻³ rad), either side of glam's arc
    // shortcut at 7·10⁻⁴ rad, which takes such a bone for the reference's and leaves its
    // rotations that far off (8.7·10⁻⁵ in a component at 0.01°).
    let s = Skeleton::h36m();
    let set = shipped();
    let bound = set.bind(&s).unwrap();
    let world = Quat::from_rotation_x(FRAC_PI_2);
    let mut rng = rng(23);
    for deg in [0.01, 0.03, 0.08] {
        let (engine, x) = re_axed_resting(world, 9, |name| match name {
            "Hips" => (0.0, 0.0),
            name if name.starts_with("Left") => (deg, 0.0),
            _ => (0.0, -deg),
        });
        let binding = EngineBinding::new(&set, &s, &engine, world).unwrap();
        for _ in 0..50 {
            let mut q = vec![Quat::IDENTITY; s.len()];
            for j in bound.joints() {
                q[j.index()] = uniform_so3(&mut rng).to_quat(Composition::Intrinsic);
            }
            let e = engine_pose(&s, world, &x, &q);
            for j in bound.joints() {
                let (back, want) = (binding.to_limits(j.index(), e[j.index()]).unwrap(), q[j.index()]);
                let off = (Vec4::from(back) * back.dot(want).signum() - Vec4::from(want)).length();
                assert!(off < 1e-5, "{} at {deg}°: {back} vs {want} ({off})", j.name());
            }
        }
    }
}

#[test]
fn the_rest_arc_is_the_shortest_arc_to_rounding_at_every_angle() {
    let mut rng = rng(31);
    let mut unit = || uniform_so3(&mut rng).to_quat(Composition::Intrinsic) * Vec3::Y;
    for i in 0..100_000 {
        let from = unit().normalize();
        // Exactly opposite; tilted 10⁻² to 10⁻⁷ rad off `from` or off `−from`; anywhere.
        let tilt = 10f32.powi(-2 - i / 4 % 6);
        let across = (unit() - from * from.dot(unit())).normalize();
        let to = match i % 4 {
            0 => -from,
            1 => Quat::from_axis_angle(across, tilt) * from,
            2 => Quat::from_axis_angle(across, std::f32::consts::PI - tilt) * from,
            _ => unit(),
        };
        let q = shortest_arc(from, to);
        assert!((q * from - to).length() < 1e-6, "{from} to {to}: reaches {}", q * from);
        // The shortest arc turns about an axis square to both.
        let axis = Vec3::new(q.x, q.y, q.z);
        assert!(axis.dot(from).abs() < 1e-6 && axis.dot(to).abs() < 1e-6, "{from} to {to}: about {axis}");
    }
}

#[test]
fn an_engine_pose_projected_by_either_judge_is_valid_when_judged_again() {
    // The round trip through a re-axed engine's frames rounds every rotation in `f32`: a
    // projection that stopped exactly on the network's boundary would come back rejected.
    let set = shipped();
    let s = Skeleton::h36m();
    let world = Quat::from_rotation_x(FRAC_PI_2);
    let (engine, _) = re_axed(world, true, 3);
    let binding = EngineBinding::new(&set, &s, &engine, world).unwrap();
    let mut rng = rng(29);
    let (mut out, mut scratch, mut verdict) = (EngineProjection::default(), Vec::new(), PoseVerdict::default());
    for judge in [Judge::Map, Judge::Discriminator] {
        let (mut projected, mut rejected) = (0, Vec::new());
        for _ in 0..150 {
            let pose: Vec<Quat> =
                (0..engine.len()).map(|_| uniform_so3(&mut rng).to_quat(Composition::Intrinsic)).collect();
            binding.project_into(&pose, judge, &mut out);
            binding.judge_into(out.rotations(), judge, &mut scratch, &mut verdict);
            for jp in out.limits().joints() {
                if jp.result.is_ok_and(|p| p.outcome == Outcome::Projected) {
                    projected += 1;
                    if !verdict.of(jp.joint).unwrap().is_valid() {
                        rejected.push((jp.joint, verdict.of(jp.joint).unwrap().probability));
                    }
                }
            }
        }
        assert!(projected > 1000, "{judge:?}: {projected}");
        assert!(
            rejected.is_empty(),
            "{judge:?}: {} of {projected} rejected, e.g. {:?}",
            rejected.len(),
            &rejected[..1]
        );
    }
}

#[test]
fn an_engine_pose_of_any_finite_length_is_judged_as_its_unit_pose() {
    let set = shipped();
    let s = Skeleton::h36m();
    let world = Quat::from_rotation_z(0.7);
    let (engine, _) = re_axed(world, true, 11);
    let binding = EngineBinding::new(&set, &s, &engine, world).unwrap();
    let mut rng = rng(13);
    let pose: Vec<Quat> = (0..engine.len()).map(|_| uniform_so3(&mut rng).to_quat(Composition::Intrinsic)).collect();
    let (mut scratch, mut unit, mut long) = (Vec::new(), PoseVerdict::default(), PoseVerdict::default());
    binding.judge_into(&pose, Judge::Discriminator, &mut scratch, &mut unit);
    // The largest: a component of f32::MAX, a length past it, which the conversion's products
    // overflow unless the rotation is scaled down first.
    let longest = |q: Quat| {
        let v = Vec4::from(q);
        Quat::from_vec4(v / v.abs().max_element() * f32::MAX)
    };
    for scale in [Some(1e-9), Some(3e19), None] {
        let scaled: Vec<Quat> = pose.iter().map(|&q| scale.map_or_else(|| longest(q), |s| q * s)).collect();
        binding.judge_into(&scaled, Judge::Discriminator, &mut scratch, &mut long);
        for (a, b) in unit.joints().iter().zip(long.joints()) {
            let (pa, pb) = (a.probability.unwrap(), b.probability.unwrap_or(f32::NAN));
            assert!((pa - pb).abs() < 1e-4, "joint {} ×{scale:?}: p = {pa} vs {pb}", a.joint);
        }
    }
}

#[test]
fn the_joint_axes_are_the_limits_frame_in_the_engines_parent_frame() {
    let set = shipped();
    let s = Skeleton::h36m();
    // The reference itself: the axes are the joint frame's, `a·(x, y, z)`.
    let same = EngineSkeleton::from_skeleton(&s).unwrap();
    let binding = EngineBinding::new(&set, &s, &same, Quat::IDENTITY).unwrap();
    let leg = s.index_of("RightUpLeg").unwrap();
    let [x, y, z] = binding.joint_axes(leg).unwrap();
    assert!(
        y.abs_diff_eq(-Vec3::Y, 1e-6) && x.abs_diff_eq(-Vec3::X, 1e-6) && z.abs_diff_eq(Vec3::Z, 1e-6),
        "{x} {y} {z}"
    );
    let e = Quat::from_rotation_x(0.3);
    assert_eq!(binding.to_limits(leg, e), Some(e));
    assert!(binding.joint_axes(0).is_none() && binding.to_limits(0, e).is_none());
    // Re-axed: swinging the engine joint about its `x` axis by θ is a swing `s1 = θ` to the limits.
    let world = Quat::from_rotation_x(FRAC_PI_2);
    let (engine, x_frames) = re_axed(world, true, 8);
    let binding = EngineBinding::new(&set, &s, &engine, world).unwrap();
    let arm = s.index_of("LeftArm").unwrap();
    let [ax, _, _] = binding.joint_axes(arm).unwrap();
    let zero = x_frames[s.joints()[arm].parent.unwrap()].conjugate() * x_frames[arm];
    let e = Quat::from_axis_angle(ax, 0.4) * zero;
    let st = set.get("LeftArm").unwrap().swing_twist(binding.to_limits(arm, e).unwrap()).unwrap();
    assert!((st.s1 - 0.4).abs() < 1e-5 && st.s2.abs() < 1e-5 && st.tau.abs() < 1e-5, "{st:?}");
}

#[test]
fn engine_skeletons_are_checked_and_missing_joints_named() {
    let j = |name: &str, parent: Option<usize>| EngineJoint {
        name: name.into(),
        parent,
        offset: Vec3::Y,
        rest: Quat::IDENTITY,
        end: None,
    };
    assert_eq!(EngineSkeleton::new(vec![]), Err(EngineBindError::Empty));
    assert!(matches!(
        EngineSkeleton::new(vec![j("a", None), j("b", Some(1))]),
        Err(EngineBindError::Hierarchy { index: 1, .. })
    ));
    assert!(matches!(
        EngineSkeleton::new(vec![j("a", None), j("b", None)]),
        Err(EngineBindError::Hierarchy { index: 1, .. })
    ));
    let mut bad = j("b", Some(0));
    bad.rest = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
    assert!(matches!(EngineSkeleton::new(vec![j("a", None), bad]), Err(EngineBindError::NotFinite { .. })));
    let set = shipped();
    let s = Skeleton::h36m();
    let e = EngineSkeleton::new(vec![j("Hips", None), j("Spine", Some(0))]).unwrap();
    let err = EngineBinding::new(&set, &s, &e, Quat::IDENTITY).unwrap_err();
    assert!(
        matches!(&err, EngineBindError::MissingJoint { joint, parent, under } if joint == "RightUpLeg" && parent == "Hips" && under == "Hips"),
        "{err}"
    );
    // The engine's first joint stands for the reference's root, whatever its name, and the
    // message names it.
    let e = EngineSkeleton::new(vec![j("Armature", None), j("Hips", Some(0))]).unwrap();
    let err = EngineBinding::new(&set, &s, &e, Quat::IDENTITY).unwrap_err().to_string();
    assert!(err.contains("no joint 'RightUpLeg' as a child of its joint 'Armature'"), "{err}");
    // Rest rotations of any finite length, and offsets of any finite size, are the same
    // skeleton: nothing overflows on the way to the joint frames.
    let (engine, _) = re_axed(Quat::IDENTITY, true, 5);
    let huge = |q: Quat| q * Vec4::from(q).abs().max_element().recip() * 3.4e38;
    let scaled: Vec<EngineJoint> = engine
        .joints()
        .iter()
        .map(|j| EngineJoint { rest: huge(j.rest), offset: j.offset * 1e20, ..j.clone() })
        .collect();
    let scaled = EngineSkeleton::new(scaled).unwrap();
    let (a, b) = (
        EngineBinding::new(&set, &s, &engine, Quat::IDENTITY).unwrap(),
        EngineBinding::new(&set, &s, &scaled, huge(Quat::IDENTITY)).unwrap(),
    );
    let q = Quat::from_rotation_x(0.4);
    for k in 0..s.len() {
        if let (Some(qa), Some(qb)) = (a.to_limits(k, q), b.to_limits(k, q)) {
            assert!(qa.dot(qb).abs() > 1.0 - 1e-6, "{}: {qa} vs {qb}", s.joints()[k].name);
        }
    }
    let e = EngineSkeleton::new(vec![j("Hips", None)]).unwrap();
    for world in [Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0), Quat::from_xyzw(0.0, 0.0, 0.0, 0.0)] {
        let err = EngineBinding::new(&set, &s, &e, world).unwrap_err();
        assert!(matches!(err, EngineBindError::World(_)), "{err}");
    }
    // Without its end site, the head's bone can come from `end`; without either it is missing.
    let full: Vec<EngineJoint> = s
        .joints()
        .iter()
        .map(|k| EngineJoint {
            name: k.name.clone(),
            parent: k.parent,
            offset: k.offset,
            rest: Quat::IDENTITY,
            end: None,
        })
        .collect();
    let head = s.index_of("Head").unwrap();
    let site = head + 1;
    let mut no_site: Vec<EngineJoint> =
        full.iter().enumerate().filter(|&(i, _)| i != site).map(|(_, j)| j.clone()).collect();
    for j in &mut no_site {
        j.parent = j.parent.map(|p| if p > site { p - 1 } else { p });
    }
    let err = EngineBinding::new(&set, &s, &EngineSkeleton::new(no_site.clone()).unwrap(), Quat::IDENTITY).unwrap_err();
    assert!(matches!(&err, EngineBindError::MissingBone { joint } if joint == "Head"), "{err}");
    no_site[head].end = Some(Vec3::new(0.0, 115.0, 0.0));
    let from_end = EngineBinding::new(&set, &s, &EngineSkeleton::new(no_site).unwrap(), Quat::IDENTITY).unwrap();
    // An end site of zero length gives no direction either: `end` is taken then too.
    let mut zero_site = full.clone();
    zero_site[site].offset = Vec3::ZERO;
    let err =
        EngineBinding::new(&set, &s, &EngineSkeleton::new(zero_site.clone()).unwrap(), Quat::IDENTITY).unwrap_err();
    assert!(matches!(&err, EngineBindError::MissingBone { joint } if joint == "Head"), "{err}");
    zero_site[head].end = Some(Vec3::new(0.0, 115.0, 0.0));
    let zero = EngineBinding::new(&set, &s, &EngineSkeleton::new(zero_site).unwrap(), Quat::IDENTITY).unwrap();
    assert_eq!(zero.joint_axes(head), from_end.joint_axes(head));
    // Global rest orientations give the same skeleton as local ones.
    let world = Quat::from_rotation_x(FRAC_PI_2);
    let (engine, _) = re_axed(world, true, 3);
    let globals = engine.rest_globals();
    let mut positions = vec![Vec3::ZERO; engine.len()];
    for (k, joint) in engine.joints().iter().enumerate() {
        if let Some(p) = joint.parent {
            positions[k] = positions[p] + globals[p] * joint.offset;
        }
    }
    let names: Vec<&str> = engine.joints().iter().map(|j| j.name.as_str()).collect();
    let parents: Vec<Option<usize>> = engine.joints().iter().map(|j| j.parent).collect();
    let again = EngineSkeleton::from_globals(&names, &parents, &positions, &globals).unwrap();
    for (a, b) in again.joints().iter().zip(engine.joints()).skip(1) {
        assert!(a.offset.abs_diff_eq(b.offset, 1e-3) && a.rest.dot(b.rest).abs() > 1.0 - 1e-5, "{}", a.name);
    }
}

/// Another person's Human3.6M skeleton as a BVH holds it (identity rest rotations, offsets in
/// the parent's frame): the reference's rest pose swung joint by joint by a few degrees
/// (`g_ref`, the rest globals), the Head's `Site` written as an end site instead of a joint.
/// Returns the skeleton, each reference joint's index in it and `g_ref`.
fn another_person() -> (Skeleton, Vec<Option<usize>>, Vec<Quat>) {
    let s = Skeleton::h36m();
    let swing = |name: &str| match name {
        "Hips" => (0.0, 0.0),
        "LeftUpLeg" | "LeftArm" => (4.0, -2.5),
        "RightUpLeg" | "RightArm" => (-3.0, 1.5),
        "LeftLeg" | "RightLeg" => (2.0, 0.0),
        "Spine" | "Spine1" | "Neck" => (1.5, 2.0),
        _ => (-1.0, 3.0),
    };
    let mut g_ref = vec![Quat::IDENTITY; s.len()];
    for (k, joint) in s.joints().iter().enumerate() {
        let (a, b) = swing(&joint.name);
        let rest = SwingTwist::from_degrees(a, b, 0.0).to_quat_in_frame(s.joint_frame(k), Composition::Intrinsic);
        g_ref[k] = joint.parent.map_or(Quat::IDENTITY, |p| g_ref[p]) * rest;
    }
    let head = s.joints().iter().position(|j| j.name == "Head").unwrap();
    let site = s.twist_child(head).unwrap();
    let mut index: Vec<Option<usize>> = vec![None; s.len()];
    let mut joints: Vec<Joint> = Vec::new();
    for (k, joint) in s.joints().iter().enumerate() {
        let moved = |v: Vec3| joint.parent.map_or(v, |p| g_ref[p] * v);
        if k == site {
            let h = index[head].unwrap();
            joints[h].end_site = Some(g_ref[head] * joint.offset);
            continue;
        }
        index[k] = Some(joints.len());
        joints.push(Joint {
            parent: joint.parent.and_then(|p| index[p]),
            offset: moved(joint.offset),
            ..joint.clone()
        });
    }
    (Skeleton::new(joints).unwrap(), index, g_ref)
}

#[test]
fn limits_judge_another_persons_bvh_through_its_rest_pose() {
    let set = shipped();
    let s = Skeleton::h36m();
    let bound = set.bind(&s).unwrap();
    // The reference itself converts to itself.
    let (k, same) = EngineBinding::from_motion_skeleton(&set, &s).unwrap();
    assert_eq!(k, KnownSkeleton::H36m);
    let mut rng = rng(41);
    for j in bound.joints() {
        let e = uniform_so3(&mut rng).to_quat(Composition::Intrinsic);
        assert!(same.to_limits(j.index(), e).unwrap().dot(e).abs() > 1.0 - 1e-6, "{}", j.name());
    }
    let (person, index, g_ref) = another_person();
    let e = set.bind(&person).unwrap_err();
    assert!(e.mismatches.len() >= 10, "{e}");
    let (k, binding) = EngineBinding::from_motion_skeleton(&set, &person).unwrap();
    assert_eq!((k, binding.engine_len()), (KnownSkeleton::H36m, person.len()));
    // The same physical pose: G_person_j = G_ref_j · g_ref_j⁻¹, so e_j = g_ref_p · q_j · g_ref_j⁻¹.
    for _ in 0..200 {
        for j in bound.joints() {
            let (r, p) = (j.index(), s.joints()[j.index()].parent.unwrap());
            let q = uniform_so3(&mut rng).to_quat(Composition::Intrinsic);
            let e = g_ref[p] * q * g_ref[r].conjugate();
            let engine = index[r].unwrap();
            assert_eq!(binding.engine_index(r), Some(engine));
            let back = binding.to_limits(engine, e).unwrap();
            let off = (Vec4::from(back) * back.dot(q).signum() - Vec4::from(q)).length();
            assert!(off < 1e-5, "{}: {back} vs {q} ({off})", j.name());
        }
    }
    // A skeleton without a joint the conversion needs binds not.
    let no_spine: Vec<Joint> =
        person.joints().iter().map(|j| Joint { name: j.name.replace("Spine1", "Chest"), ..j.clone() }).collect();
    let e = EngineBinding::from_motion_skeleton(&set, &Skeleton::new(no_spine).unwrap()).err().unwrap();
    assert!(matches!(&e, EngineBindError::MissingJoint { joint, .. } if joint == "Spine1"), "{e}");
    // Limits of a skeleton of their own have no rest pose to convert to.
    let mut joints = s.joints().to_vec();
    joints[s.joints().iter().position(|j| j.name == "Neck").unwrap()].name = "Nape".into();
    let other = Skeleton::new(joints).unwrap();
    let head = other.joints().iter().position(|j| j.name == "Head").unwrap();
    let mut map = crate::lookup_map::LookupMapBuilder::new(crate::bins::Grid::PAPER);
    map.add(SwingTwist::new(0.1, 0.2, 0.0));
    let model = crate::JointModel::from_map(
        crate::skeleton::JointSpec::from_skeleton(&other, head).unwrap(),
        map.build(),
        crate::Provenance::default(),
    );
    let bytes = model.to_bytes().unwrap();
    let own = LimitSet::from_bytes("own", [("Head.jlim", &bytes[..])]).unwrap();
    assert!(own.bind(&other).is_ok());
    assert_eq!(EngineBinding::from_motion_skeleton(&own, &other).err(), Some(EngineBindError::NoReference));
}
