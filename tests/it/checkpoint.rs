//! A run resumed from a checkpoint is the run that never stopped: its
//! history, steps and summary equal the uninterrupted run's bit for bit
//! (all but the wall time), through rupture, rest skipping, two threads and
//! the adaptive implicit step.

use maille::integrators::IntegratorSettings;
use maille::scenario::Scenario;
use maille::simulation::{Checkpoint, RunOutput, Simulation, StepRecord, Summary};
use std::sync::atomic::AtomicBool;

/// A 31² sheet of the paper's material at 600 m/s: links break within the
/// run.
fn scenario(implicit: bool) -> Scenario {
    let mut s = Scenario {
        name: "checkpoint".into(),
        ..Scenario::default()
    };
    s.sheet.nodes_per_side = 31;
    s.sheet.side = 0.0225;
    s.threads = 2;
    s.end.t_end = 2.5e-5;
    s.end.stop_on_perforation = false;
    if implicit {
        s.integrator = IntegratorSettings::implicit_midpoint();
        s.end.t_end = 3e-6;
    }
    s
}

fn without_wall(mut s: Summary) -> Summary {
    s.wall_time_s = 0.0;
    s
}

/// Runs to the end, stepping by hand, the steps collected.
fn finish(mut sim: Simulation, mut steps: Vec<StepRecord>) -> (RunOutput, Vec<StepRecord>) {
    while sim.outcome().is_none() {
        sim.step().unwrap();
        steps.extend(sim.drain_steps());
    }
    let out = sim.run_until(&AtomicBool::new(false));
    (out, steps)
}

#[test]
fn a_resumed_run_is_the_run_that_never_stopped() {
    for implicit in [false, true] {
        let s = scenario(implicit);
        let (whole, whole_steps) = finish(Simulation::new(&s).unwrap(), Vec::new());
        assert!(
            whole.summary.broken_links > 0 || implicit,
            "no link broke: {:?}",
            whole.summary
        );

        // Stop a third of the way, write the checkpoint, read it back.
        let mut sim = Simulation::new(&s).unwrap();
        let mut steps = Vec::new();
        let stop_at = whole.summary.steps / 3;
        while sim.sheet().totals().steps < stop_at {
            sim.step().unwrap();
            steps.extend(sim.drain_steps());
        }
        let path = std::env::temp_dir().join(format!(
            "maille-checkpoint-{}-{implicit}.bin",
            std::process::id()
        ));
        sim.checkpoint().unwrap().write(&path).unwrap();
        drop(sim);
        let checkpoint = Checkpoint::read(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        assert_eq!(checkpoint.steps, stop_at);
        let (resumed, resumed_steps) = finish(Simulation::resume(checkpoint).unwrap(), steps);

        assert_eq!(
            without_wall(resumed.summary.clone()),
            without_wall(whole.summary.clone()),
            "implicit {implicit}"
        );
        assert_eq!(resumed.history, whole.history, "implicit {implicit}");
        assert_eq!(resumed_steps, whole_steps, "implicit {implicit}");
        let bits = |o: &RunOutput| {
            o.history
                .rows
                .iter()
                .map(|r| (r.time.to_bits(), r.projectile_velocity.z.to_bits()))
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&resumed), bits(&whole));
    }
}

#[test]
fn a_file_that_is_not_a_checkpoint_is_refused_by_name() {
    let dir = std::env::temp_dir().join(format!("maille-not-checkpoint-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = dir.join("text.bin");
    std::fs::write(&text, "name = \"a scenario\"\n").unwrap();
    let e = Checkpoint::read(&text).err().unwrap().to_string();
    assert!(
        e.contains("text.bin") && e.contains("not a maille checkpoint"),
        "{e}"
    );

    // A checkpoint cut short.
    let mut s = scenario(false);
    s.sheet.nodes_per_side = 11;
    s.sheet.side = 0.0075;
    let cut = dir.join("cut.bin");
    Simulation::new(&s)
        .unwrap()
        .checkpoint()
        .unwrap()
        .write(&cut)
        .unwrap();
    let bytes = std::fs::read(&cut).unwrap();
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let e = Checkpoint::read(&cut).err().unwrap().to_string();
    assert!(e.contains("cut.bin") && e.contains("cut short"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
