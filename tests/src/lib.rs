//! Shared helpers of the end-to-end tests.

use std::fmt::Write;
use std::path::PathBuf;

/// The shared data directory: `JOINT_LIMITS_DATA`, else `../shared/data` beside the repository.
#[must_use]
pub fn data_root() -> PathBuf {
    std::env::var_os("JOINT_LIMITS_DATA")
        .map_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/data"), PathBuf::from)
}

/// `sub` under the shared data directory, or `None` when it is missing outside CI, so a fresh
/// clone without the data passes.
///
/// # Panics
/// When the data is missing and `CI=true`: real-data tests must not skip in CI.
#[must_use]
pub fn shared_data(sub: &str) -> Option<PathBuf> {
    let path = data_root().join(sub);
    if path.exists() {
        return Some(path);
    }
    assert!(
        std::env::var("CI").as_deref() != Ok("true"),
        "shared data {} is missing; set JOINT_LIMITS_DATA to the data directory",
        path.display()
    );
    eprintln!("skipping: shared data {} not found (set JOINT_LIMITS_DATA)", path.display());
    None
}

/// `motion` (Human3.6M frames) as the BVH of another person: the reference's rest pose swung
/// joint by joint by a few degrees times `scale` (rest globals `g`), every bone and end point
/// moved with it, and each joint's rotation the same physical pose's in that skeleton,
/// `e_j = g_parent · q_j · g_j⁻¹`; the Head's `Site` written as an `End Site`, and every joint's
/// children in the reverse order.
///
/// # Panics
/// If `motion`'s skeleton has no `Head`.
#[must_use]
pub fn another_persons_bvh(motion: &joint_limits::Motion, scale: f32) -> String {
    use joint_limits::glam::{EulerRot, Quat};
    use joint_limits::{Composition, SwingTwist};
    let s = &motion.skeleton;
    let swing = |name: &str| match name {
        "Hips" => (0.0, 0.0),
        "LeftUpLeg" | "LeftArm" => (4.0, -2.5),
        "RightUpLeg" | "RightArm" => (-3.0, 1.5),
        "Spine" | "Neck" => (1.5, 2.0),
        _ => (-1.0, 3.0),
    };
    let mut g = vec![Quat::IDENTITY; s.len()];
    for (k, joint) in s.joints().iter().enumerate() {
        let (a, b) = swing(&joint.name);
        let rest = SwingTwist::from_degrees(scale * a, scale * b, 0.0)
            .to_quat_in_frame(s.joint_frame(k), Composition::Intrinsic);
        g[k] = joint.parent.map_or(Quat::IDENTITY, |p| g[p]) * rest;
    }
    let children = |k: usize| (0..s.len()).rev().filter(move |&c| s.joints()[c].parent == Some(k));
    let head = s.joints().iter().position(|j| j.name == "Head").unwrap();
    let site = |c: usize| s.joints()[c].name == "Site";
    let mut text = String::from("HIERARCHY\n");
    let mut order = Vec::new();
    fn write(
        s: &joint_limits::Skeleton,
        k: usize,
        g: &[Quat],
        text: &mut String,
        order: &mut Vec<usize>,
        children: &dyn Fn(usize) -> Vec<usize>,
        end_site: &dyn Fn(usize, usize) -> bool,
    ) {
        let j = &s.joints()[k];
        let offset = j.parent.map_or(j.offset, |p| g[p] * j.offset);
        let leaf = children(k).is_empty();
        let kind = if j.parent.is_none() { "ROOT" } else { "JOINT" };
        let channels = match (j.parent, leaf) {
            (None, _) => "6 Xposition Yposition Zposition Zrotation Yrotation Xrotation",
            (Some(_), true) => "0",
            (Some(_), false) => "3 Zrotation Yrotation Xrotation",
        };
        writeln!(text, "{kind} {}\n{{\nOFFSET {} {} {}\nCHANNELS {channels}", j.name, offset.x, offset.y, offset.z)
            .unwrap();
        order.push(k);
        for c in children(k) {
            if end_site(k, c) {
                let end = g[k] * s.joints()[c].offset;
                writeln!(text, "End Site\n{{\nOFFSET {} {} {}\n}}", end.x, end.y, end.z).unwrap();
            } else {
                write(s, c, g, text, order, children, end_site);
            }
        }
        text.push_str("}\n");
    }
    let kids = |k: usize| children(k).collect::<Vec<_>>();
    write(s, 0, &g, &mut text, &mut order, &kids, &|k, c| k == head && site(c));
    writeln!(text, "MOTION\nFrames: {}\nFrame Time: {}", motion.frames.len(), 1.0 / motion.frame_rate).unwrap();
    let degrees = |q: Quat| {
        let (z, y, x) = q.to_euler(EulerRot::ZYX);
        format!("{:.6} {:.6} {:.6}", z.to_degrees(), y.to_degrees(), x.to_degrees())
    };
    for frame in &motion.frames {
        let mut values = vec!["0 0 0".to_owned()];
        for &k in &order {
            let j = &s.joints()[k];
            match j.parent {
                None => values.push(degrees(frame.rotations[k])),
                Some(_) if kids(k).is_empty() => {}
                Some(p) => values.push(degrees(g[p] * frame.rotations[k] * g[k].conjugate())),
            }
        }
        writeln!(text, "{}", values.join(" ")).unwrap();
    }
    text
}
