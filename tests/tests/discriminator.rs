//! Discriminators end to end (paper §4.2, §5, Table 1): the pipeline on a generated map, the
//! model files it writes, and the shipped `assets/h36m/paper` discriminators, which must
//! reproduce their recorded test figures and match or beat the paper's Table 1.

use joint_limits::glam::Quat;
use joint_limits::sampling::{SyntheticDataset, rng, uniform_cube};
use joint_limits::{Activation, Grid, JointModel, JointSpec, LookupMapBuilder, Provenance, Skeleton, SwingTwist};
use rand::RngExt;
use std::path::Path;
use train::mlp;
use train::pipeline::{self, LearnArgs};

/// A map whose valid swings fill an ellipse and whose twist band slides with s1.
fn generated_model() -> JointModel {
    let mut b = LookupMapBuilder::new(Grid::PAPER);
    let mut rng = rng(11);
    for _ in 0..300_000 {
        let (s1, s2): (f32, f32) = (rng.random_range(-1.2..1.2), rng.random_range(-0.8..0.8));
        if (s1 / 1.2).powi(2) + (s2 / 0.8).powi(2) < 1.0 {
            b.add(SwingTwist::new(s1, s2, rng.random_range(-1.0 + 0.5 * s1..0.6 + 0.5 * s1)));
        }
    }
    let s = Skeleton::h36m();
    let spec = JointSpec::from_skeleton(&s, s.index_of("RightUpLeg").unwrap()).unwrap();
    let provenance =
        Provenance { dataset: "generated".into(), map_command: "generated_model()".into(), ..Provenance::default() };
    JointModel::from_map(spec, b.build(), provenance)
}

fn small_args(out: &Path) -> LearnArgs {
    LearnArgs {
        data: None,
        format: None,
        maps: None,
        hidden: vec![8, 4],
        ensemble: 2,
        seed: 5,
        threads: None,
        out: Some(out.to_owned()),
        json: true,
        activation: Activation::Tanh,
        epochs: 10,
        samples: 80_000,
    }
}

#[test]
fn pipeline_learns_a_map_whatever_the_thread_count() {
    let model = generated_model();
    let dir = tempfile::tempdir().unwrap();
    let args = small_args(dir.path());
    let run = |threads| {
        pipeline::pool(Some(threads))
            .unwrap()
            .install(|| pipeline::learn_joint(&args, &model, &indicatif::ProgressBar::hidden()))
            .unwrap()
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one.sizes.len(), 2);
    assert_eq!(one.sizes.iter().map(|s| s.hidden).collect::<Vec<_>>(), [4, 8], "sizes sorted");
    for (a, b) in one.sizes.iter().zip(&two.sizes) {
        assert_eq!(a.discriminator, b.discriminator, "h={}: same networks on 1 and 2 threads", a.hidden);
        assert_eq!((a.index, a.validation, a.test), (b.index, b.validation, b.test));
    }
    assert_eq!((one.hidden, one.accuracy), (two.hidden, two.accuracy));
    // The reported figures are the chosen network's test figures, and they are good: a blob
    // with a sliding twist band is easy for 4 or 8 tanh units.
    let chosen = one.sizes.iter().find(|s| s.hidden == one.hidden).unwrap();
    assert_eq!(chosen.test.accuracy, one.accuracy);
    assert!(one.accuracy > 95.0, "{one:?}");
    assert!((one.accuracy + one.false_positive + one.false_negative - 100.0).abs() < 1e-3);
    assert_eq!(pipeline::plateau(&one.sizes).hidden, one.hidden);
    // A generated map is not the paper's Human3.6M joint: no row of Table 1 beside it.
    assert_eq!(one.paper, None);

    // The JSON object of the CLI contract, with the paper's row a Human3.6M joint has.
    let human = pipeline::JointResult { paper: pipeline::paper_row("RightUpLeg"), ..one.clone() };
    assert_eq!(human.paper.unwrap().accuracy, 98.7, "RightUpLeg's row of Table 1");
    let json = serde_json::to_value(&human).unwrap();
    let mut keys: Vec<&str> = json.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort_unstable();
    assert_eq!(keys, ["accuracy", "false_negative", "false_positive", "hidden", "joint", "paper", "seconds", "sizes"]);
    let hidden: Vec<u64> = json["sizes"].as_array().unwrap().iter().map(|s| s["hidden"].as_u64().unwrap()).collect();
    assert_eq!(hidden, one.sizes.iter().map(|s| s.hidden as u64).collect::<Vec<_>>());
    let mut paper: Vec<&str> = json["paper"].as_object().unwrap().keys().map(String::as_str).collect();
    paper.sort_unstable();
    assert_eq!(paper, ["accuracy", "false_negative", "false_positive", "hidden"]);
    assert_eq!(json["joint"], "RightUpLeg");
}

#[test]
fn learned_model_files_answer_quaternions() {
    let model = generated_model();
    let dir = tempfile::tempdir().unwrap();
    let args = small_args(dir.path());
    let result = pipeline::pool(Some(2))
        .unwrap()
        .install(|| pipeline::learn_joint(&args, &model, &indicatif::ProgressBar::hidden()))
        .unwrap();
    let command = pipeline::command_line(&args, Some("RightUpLeg"));
    let learned = pipeline::learned_model(&model, &result, &command, args.seed);
    let path = dir.path().join("RightUpLeg.jlim");
    learned.save(&path).unwrap();
    let loaded = JointModel::load(&path).unwrap();
    assert_eq!(loaded, learned);
    assert_eq!(loaded.map(), model.map(), "the map is unchanged");
    let metrics = loaded.metrics().unwrap();
    assert_eq!((metrics.hidden, metrics.accuracy), (result.hidden, result.accuracy));
    let p = loaded.provenance();
    assert_eq!((p.seed, p.map_command.as_str()), (Some(5), "generated_model()"));
    let training = p.training_command.as_deref().unwrap();
    assert!(training.starts_with("train --joint RightUpLeg"), "{training}");
    assert!(training.contains("--seed 5") && training.contains("--samples 80000") && !training.contains("--out"));

    // Queried by joint-local quaternion, the model scores on its test split what it recorded
    // (up to rotations whose decomposition round trip lands on the other side of the boundary).
    let d = loaded.discriminator().unwrap();
    assert_eq!(d.hidden(), result.hidden);
    let ds = SyntheticDataset::generate(model.map(), args.samples, pipeline::dataset_seed(args.seed, "RightUpLeg"));
    let quats: Vec<Quat> =
        ds.test.iter().map(|l| l.st.to_quat_in_frame(loaded.frame(), loaded.composition())).collect();
    let mut batch = vec![false; quats.len()];
    loaded.classify(&quats, &mut batch);
    let mut right = 0;
    for ((q, &b), l) in quats.iter().zip(&batch).zip(&ds.test) {
        assert_eq!(loaded.is_valid(*q), b);
        assert_eq!(loaded.is_valid(*q), loaded.probability(*q) >= 0.5);
        right += usize::from(b == l.valid);
    }
    let accuracy = 100.0 * right as f32 / ds.test.len() as f32;
    assert!((accuracy - metrics.accuracy).abs() < 0.2, "{accuracy} vs recorded {}", metrics.accuracy);
    assert!(!loaded.is_valid(Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0)));
    assert_eq!(loaded.probability(Quat::from_xyzw(0.0, 0.0, 0.0, 0.0)), 0.0);
}

#[test]
fn evaluation_splits_errors_by_kind() {
    let model = generated_model();
    let ds = SyntheticDataset::generate(model.map(), 40_000, 2);
    let set = mlp::TrainingSet::new(&ds.train);
    // Few epochs keep the debug-build test fast.
    let cfg = mlp::TrainConfig { max_epochs: 4, ..train::bench::config() };
    let t = mlp::train(&cfg, &set, &ds.validation, &mut rng(9));
    let c = mlp::evaluate(&t.discriminator, &ds.test);
    // Count by hand.
    let mut fp = 0;
    let mut fn_ = 0;
    for l in &ds.test {
        match (l.valid, t.discriminator.is_valid(l.st)) {
            (false, true) => fp += 1,
            (true, false) => fn_ += 1,
            _ => {}
        }
    }
    let pct = |k: usize| 100.0 * k as f32 / ds.test.len() as f32;
    assert!(
        (c.false_positive - pct(fp)).abs() < 0.05 && (c.false_negative - pct(fn_)).abs() < 0.05,
        "{c:?} vs {fp} {fn_}"
    );
    // Cube samples far outside the blob are invalid to the network too.
    let mut rng = rng(4);
    let far: Vec<SwingTwist> = (0..2000).map(|_| uniform_cube(&mut rng)).filter(|s| s.s1.abs() > 2.0).collect();
    assert!(far.iter().filter(|s| t.discriminator.is_valid(**s)).count() * 50 < far.len());
}

/// The number after `flag` in a command line.
fn flag_value(command: &str, flag: &str) -> Option<String> {
    let mut words = command.split_whitespace();
    words.by_ref().find(|w| *w == flag)?;
    words.next().map(str::to_owned)
}

#[test]
fn shipped_discriminators_reproduce_their_figures_and_table_1() {
    let set = joint_limits::shipped::get("h36m/paper").unwrap().load().unwrap();
    for row in pipeline::PAPER_TABLE_1 {
        let model = set.get(row.joint).unwrap_or_else(|| panic!("no shipped model of {}", row.joint));
        let d = model.discriminator().unwrap_or_else(|| panic!("{}: no discriminator", row.joint));
        let m = model.metrics().unwrap_or_else(|| panic!("{}: no metrics", row.joint));
        let p = model.provenance();
        let training = p.training_command.as_deref().unwrap_or_else(|| panic!("{}: no training command", row.joint));
        assert!(
            training.starts_with("train table") || training.starts_with("train --joint"),
            "{}: {training}",
            row.joint
        );
        let seed = p.seed.expect("a seed");
        let samples: usize =
            flag_value(training, "--samples").and_then(|s| s.parse().ok()).expect("--samples in the command");
        assert_eq!(d.hidden(), m.hidden);
        // The recorded figures are those of this network on the test split it was chosen for.
        let ds = SyntheticDataset::generate(model.map(), samples, pipeline::dataset_seed(seed, model.joint()));
        let c = mlp::evaluate(d, &ds.test);
        assert!((c.accuracy - m.accuracy).abs() < 1e-4, "{}: recorded {m:?}, measured {c:?}", row.joint);
        assert!(
            (c.false_positive - m.false_positive).abs() < 1e-4 && (c.false_negative - m.false_negative).abs() < 1e-4
        );
        // The paper's Table 1 (§5): ours at or above its accuracy.
        assert!(m.accuracy >= row.accuracy, "{}: {:.2} % < the paper's {} %", row.joint, m.accuracy, row.accuracy);
    }
}
