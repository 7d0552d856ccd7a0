//! Limits of one data set judging the other's frames (`train eval --retarget`), and the CMU
//! ASF's hand-made limits beside them (`train eval --asf`), on the shared data.

use joint_limits::glam::Quat;
use joint_limits::shipped::LimitsArg;
use joint_limits::{Frame, Judge, KnownSkeleton, MotionReader, PoseVerdict, Retarget, SHARED_JOINTS, Skeleton};
use joint_limits_tests::shared_data;
use std::path::Path;
use train::asf_baseline::AsfBaseline;
use train::eval::{evaluate, evaluate_with};
use train::scan::JudgedData;

fn shipped(name: &str) -> Option<LimitsArg> {
    Some(name.parse().unwrap())
}

fn retargeted(data: &Path, limits: &str, to: KnownSkeleton) -> JudgedData {
    JudgedData { retarget: Some(to), ..JudgedData::new(data, shipped(limits)) }
}

/// Per shared joint, the share of `file`'s frames the map of `limits` accepts when each frame's
/// rotations reach the other skeleton through `to_target`.
fn acceptance(dir: &Path, limits: &str, to_target: impl Fn(&[Quat], &mut Vec<Quat>)) -> Vec<(String, f64)> {
    let set = shipped(limits).unwrap().load().unwrap();
    let files = joint_limits::motion_files(dir).unwrap().files;
    let from = KnownSkeleton::of(MotionReader::open(&files[0], None).unwrap().skeleton()).unwrap();
    let to = KnownSkeleton::ALL.iter().copied().find(|&k| k != from).unwrap();
    let set = set.filtered(|m| SHARED_JOINTS.iter().any(|s| s.0 == m.joint())).unwrap();
    let bound = set.bind(&to.skeleton()).unwrap();
    let (mut frame, mut verdict, mut locals) = (Frame::default(), PoseVerdict::default(), Vec::new());
    let mut inside = vec![0u64; bound.len()];
    let mut frames = 0u64;
    for file in &files {
        let mut reader = MotionReader::open(file, None).unwrap();
        while reader.next_frame(&mut frame).unwrap() {
            to_target(&frame.rotations, &mut locals);
            bound.judge_into(&locals, Judge::Map, &mut verdict);
            for (n, v) in inside.iter_mut().zip(verdict.joints()) {
                *n += u64::from(v.map_valid);
            }
            frames += 1;
        }
    }
    bound.joints().iter().zip(inside).map(|(j, n)| (j.name().to_owned(), n as f64 / frames as f64)).collect()
}

/// The same-named joints' local rotations copied across as they are, the rest at rest: what
/// judging without the retargeting's rest alignment would mean.
fn copied(from: &Skeleton, to: &Skeleton) -> impl Fn(&[Quat], &mut Vec<Quat>) {
    let pairs: Vec<(usize, usize)> =
        SHARED_JOINTS.iter().map(|s| (from.index_of(s.0).unwrap(), to.index_of(s.0).unwrap())).collect();
    let n = to.len();
    move |locals, out| {
        out.clear();
        out.resize(n, Quat::IDENTITY);
        for &(a, b) in &pairs {
            out[b] = locals[a];
        }
    }
}

#[test]
fn the_rest_alignment_is_what_makes_the_other_s_limits_accept_its_frames() {
    let (Some(h36m), Some(cmu)) = (shared_data("h36m/S8"), shared_data("cmu/expmap/test")) else {
        return;
    };
    for (file, limits, from, to) in [
        (&h36m, "cmu/calibrated", KnownSkeleton::H36m, KnownSkeleton::CmuExpmap),
        (&cmu, "h36m/calibrated", KnownSkeleton::CmuExpmap, KnownSkeleton::H36m),
    ] {
        let r = Retarget::between(from, to).unwrap();
        let aligned = acceptance(file, limits, |l, out| r.retarget_into(l, out));
        let naive = acceptance(file, limits, copied(&from.skeleton(), &to.skeleton()));
        for ((joint, a), (_, n)) in aligned.iter().zip(&naive) {
            eprintln!("{from} frames under {limits}: {joint} retargeted {:.2} %, copied {:.2} %", 100.0 * a, 100.0 * n);
            assert!(a > n, "{from} {joint}: retargeted frames fit the other's limits better than copied ones");
            // The arms' rest poses differ most (straight up against a T-pose): copied, the
            // upper arms land far from where the other data set holds them.
            if joint.ends_with("Arm") {
                assert!(a - n > 0.05, "{from} {joint}: {a} against {n}");
            }
        }
    }
}

#[test]
fn train_eval_runs_across_the_two_data_sets_both_ways() {
    let (Some(h36m), Some(cmu)) = (shared_data("h36m/S8/walking_1.txt.gz"), shared_data("cmu/expmap/test")) else {
        return;
    };
    let mut shared: Vec<&str> = SHARED_JOINTS.iter().map(|s| s.0).collect();
    shared.sort_unstable();
    for (data, limits, from, to) in [
        (&h36m, "cmu/calibrated", KnownSkeleton::H36m, KnownSkeleton::CmuExpmap),
        (&cmu, "h36m/calibrated", KnownSkeleton::CmuExpmap, KnownSkeleton::H36m),
    ] {
        let e = evaluate(&retargeted(data, limits, to), 20_000, 1).unwrap();
        let mut names: Vec<&str> = e.joints.iter().map(|j| j.joint.as_str()).collect();
        names.sort_unstable();
        assert_eq!(names, shared, "{limits}: the shared joints only");
        assert_eq!(e.limits, format!("shipped {limits} (data retargeted from {from} to {to})"));
        // Limits that fit the data natively are judged natively, on the shared joints too.
        let native = if from == KnownSkeleton::H36m { "h36m/calibrated" } else { "cmu/calibrated" };
        let n = evaluate(&retargeted(data, native, to), 1_000, 1).unwrap();
        assert_eq!((n.limits, n.joints.len()), (format!("shipped {native}"), 4));
        // A method alone takes the set learned on the skeleton judged: the target's with
        // --retarget, else the data's own.
        assert_eq!(evaluate(&retargeted(data, "calibrated", to), 1_000, 1).unwrap().limits, e.limits);
        let alone = evaluate(&JudgedData::new(data, shipped("calibrated")), 1_000, 1).unwrap();
        let joints = if from == KnownSkeleton::H36m { 14 } else { 10 };
        assert_eq!((alone.limits, alone.joints.len()), (format!("shipped {native}"), joints));
        for j in &e.joints {
            eprintln!(
                "{limits} on {}: {} map {:.2} net {:?}",
                data.display(),
                j.joint,
                100.0 * j.map_accept,
                j.net_accept
            );
            // Measured: maps 88 % (CMU's LeftArm on this walk) to 100 %, networks 97.5 % and up.
            assert!(j.map_accept > 0.85 && j.net_accept.unwrap() > 0.97, "{limits} {}", j.joint);
        }
    }
}

#[test]
fn asf_limits_judge_cmu_frames_and_retargeted_h36m_frames() {
    let (Some(asf), Some(cmu), Some(h36m)) = (
        shared_data("cmu/asf_amc/zombie.asf"),
        shared_data("cmu/expmap/test/walking"),
        shared_data("h36m/S8/walking_1.txt.gz"),
    ) else {
        return;
    };
    let asf = AsfBaseline::load(&asf).unwrap();
    let e = evaluate_with(&JudgedData::new(&cmu, shipped("cmu/paper")), 50_000, 1, Some(&asf)).unwrap();
    assert_eq!(e.joints.len(), 10);
    for j in &e.joints {
        let (accept, volume) = (j.asf_accept.unwrap(), j.asf_volume.unwrap());
        let bone = asf.joint_for(&Skeleton::cmu_expmap(), &j.joint).unwrap();
        // The sampled volume is the closed form's, within four standard errors.
        let exact = asf.volume(bone).unwrap();
        assert!(
            (volume - exact).abs() < 4.0 * (exact * (1.0 - exact) / 50_000.0).sqrt(),
            "{}: {volume} {exact}",
            j.joint
        );
        assert!((0.0..=1.0).contains(&accept), "{}", j.joint);
        eprintln!("{}: ASF accept {:.2} %, volume {:.2} %", j.joint, 100.0 * accept, 100.0 * volume);
    }
    // The femur's hand-made range holds CMU walking; the spine's 65° × 60° × 60° boxes are 1.5 %
    // of SO(3), the femur's 17 %.
    let femur = e.joints.iter().find(|j| j.joint == "LeftUpLeg").unwrap();
    assert!(femur.asf_accept.unwrap() > 0.99 && (femur.asf_volume.unwrap() - 0.17).abs() < 0.01);
    // Human3.6M frames only in the CMU skeleton's frames.
    let native = evaluate_with(&JudgedData::new(&h36m, shipped("h36m/paper")), 1_000, 1, Some(&asf)).unwrap();
    assert!(native.joints.iter().all(|j| j.asf_accept.is_none()), "Human3.6M's rest axes are not the ASF's");
    let across =
        evaluate_with(&retargeted(&h36m, "cmu/paper", KnownSkeleton::CmuExpmap), 1_000, 1, Some(&asf)).unwrap();
    assert!(across.joints.iter().all(|j| j.asf_accept.is_some()));
}

/// `--plot-shared` compares the sets its tables judge with: a method alone is the set learned
/// on the `--retarget` skeleton there too.
#[test]
fn the_shared_pictures_compare_the_sets_the_tables_judge() {
    let Some(h36m) = shared_data("h36m/S8/walking_1.txt.gz") else { return };
    let input = retargeted(&h36m, "h36m/calibrated", KnownSkeleton::CmuExpmap);
    let (view, [(a, _), (b, sb)]) = train::eval::shared_sets(&input, &shipped("calibrated").unwrap()).unwrap();
    assert_eq!(
        (view, a.label(), b.label()),
        (KnownSkeleton::H36m, "shipped h36m/calibrated".into(), "shipped cmu/calibrated".into())
    );
    assert!(sb.bind(&KnownSkeleton::CmuExpmap.skeleton()).is_ok());
    let table = evaluate(&JudgedData { limits: shipped("calibrated"), ..input }, 1_000, 1).unwrap();
    assert!(table.limits.starts_with("shipped cmu/calibrated"), "{}", table.limits);
}

#[test]
fn retargeting_refuses_what_it_cannot_do() {
    let (Some(bvh), Some(h36m)) = (shared_data("cmu/bvh/131_01.bvh"), shared_data("h36m/S8/walking_1.txt.gz")) else {
        return;
    };
    let e = evaluate(&retargeted(&bvh, "h36m/paper", KnownSkeleton::H36m), 1_000, 1).err().unwrap();
    let e = format!("{e:#}");
    assert!(e.contains("131_01.bvh") && e.contains("built-in skeleton exactly (h36m, cmu-expmap)"), "{e}");
    assert!(e.contains("(h36m: 31 joints, where h36m has 32; cmu-expmap: 31 joints, where cmu-expmap has 38)"), "{e}");
    let e = evaluate(&retargeted(&h36m, "h36m/paper", KnownSkeleton::H36m), 1_000, 1).err().unwrap();
    assert!(format!("{e:#}").contains("already in the h36m skeleton"), "{e:#}");
    // Without --retarget, limits of the other skeleton do not bind.
    let e = evaluate(&JudgedData::new(&h36m, shipped("cmu/paper")), 1_000, 1).err().unwrap();
    let e = format!("{e:#}");
    assert!(e.contains("cannot judge") && e.contains("--retarget cmu-expmap judges the joints both share"), "{e}");
    assert!(e.contains("shipped sets that fit it: h36m/calibrated, h36m/paper"), "{e}");
    // A method alone on a skeleton no shipped set fits says so, and what to do.
    let e = evaluate(&JudgedData::new(&bvh, shipped("calibrated")), 1_000, 1).err().unwrap();
    let e = format!("{e:#}");
    assert!(e.contains("--limits shipped h36m/calibrated cannot judge") && e.contains("131_01.bvh"), "{e}");
    assert!(e.contains("no shipped set fits it: learn limits on this data (`train maps --data DATA"), "{e}");
}

/// The cross-data-set figures on all of the other data set's frames: Human3.6M's calibrated
/// limits on every CMU exp-map take, CMU's on every Human3.6M frame.
#[test]
fn each_calibrated_set_accepts_most_of_the_other_data_set() {
    let (Some(h36m), Some(cmu)) = (shared_data("h36m"), shared_data("cmu/expmap")) else { return };
    // (data, limits, target skeleton, frames, lowest map acceptance allowed per joint)
    for (data, limits, to, frames, bound) in [
        (&h36m, "cmu/calibrated", KnownSkeleton::CmuExpmap, 312_069, 0.89),
        (&cmu, "h36m/calibrated", KnownSkeleton::H36m, 40_331, 0.98),
    ] {
        let e = evaluate(&retargeted(data, limits, to), 2_000, 1).unwrap();
        assert_eq!(e.joints.len(), 4);
        for j in &e.joints {
            assert_eq!(j.frames, frames);
            eprintln!(
                "{limits}: {} map {:.2} % net {:.2} %",
                j.joint,
                100.0 * j.map_accept,
                100.0 * j.net_accept.unwrap()
            );
            assert!(j.map_accept > bound && j.net_accept.unwrap() > bound, "{limits} {}: {j:?}", j.joint);
        }
    }
}

/// The sets compared on the shared joints in the CMU skeleton's frames: the volumes are each
/// set's own (retargeting keeps the Haar measure) and their overlap is smaller than either.
#[test]
fn the_shared_joints_compared_in_one_frame_keep_each_set_s_volume() {
    let h36m = shipped("h36m/calibrated").unwrap().load().unwrap();
    let cmu = shipped("cmu/calibrated").unwrap().load().unwrap();
    let n = 100_000;
    let compared = train::shared::compare(&h36m, &cmu, KnownSkeleton::CmuExpmap, n, 7).unwrap();
    assert_eq!(
        compared.iter().map(|s| s.joint.as_str()).collect::<Vec<_>>(),
        ["LeftUpLeg", "RightUpLeg", "LeftArm", "RightArm"]
    );
    let close =
        |sampled: f64, exact: f64| (sampled - exact).abs() < 4.0 * (exact * (1.0 - exact) / n as f64).sqrt() + 1e-4;
    for s in &compared {
        let (a, b) = (h36m.get(&s.joint).unwrap().map().so3_volume(), cmu.get(&s.joint).unwrap().map().so3_volume());
        assert!(close(s.volume_a, a) && close(s.volume_b, b), "{}: {s:?} against {a} {b}", s.joint);
        assert!(s.volume_both < s.volume_a.min(s.volume_b) && s.volume_both > 0.0, "{}", s.joint);
        // Each set allows swing bins the other does not, and most bins are allowed by both.
        let count = |k: u8| s.bins.iter().filter(|b| b.2 == k).count();
        assert!(count(1) > 0 && count(2) > 0 && count(3) > count(1).max(count(2)), "{}", s.joint);
    }
}
