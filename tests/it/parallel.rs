//! Threads and vector width change nothing: a sheet large enough to be
//! shared among threads (229 × 229 nodes, 104 k links) struck at 600 m/s
//! gives the same history and positions bit for bit on one, two and three
//! threads, and the AVX2 path the same files as the baseline path.

use crate::common::{history_rows, position_bits};
use maille::scenario::{Scenario, SupportCase};
use maille::simulation::Simulation;

fn run(threads: usize) -> (Vec<String>, Vec<[u64; 3]>) {
    let mut s = Scenario::paper(SupportCase::Edges, 600.0);
    s.sheet.nodes_per_side = 229;
    s.threads = threads;
    let mut sim = Simulation::new(&s).unwrap();
    // No more threads than cores are started (the same results either way).
    assert_eq!(sim.sheet().threads(), threads.min(maille::machine::cores()));
    for _ in 0..400 {
        sim.step().unwrap();
    }
    assert!(
        sim.sheet().totals().plastic_work > 0.0,
        "links have yielded"
    );
    (history_rows(&sim), position_bits(sim.sheet()))
}

#[test]
fn one_two_and_three_threads_give_the_same_run_bit_for_bit() {
    let (rows1, x1) = run(1);
    assert!(rows1.len() > 10);
    for threads in [2, 3] {
        let (rows, x) = run(threads);
        assert_eq!(rows.len(), rows1.len(), "{threads} threads");
        for (a, b) in rows1.iter().zip(&rows) {
            assert_eq!(a, b, "{threads} threads");
        }
        assert!(x == x1, "{threads} threads: final positions differ");
    }
}

#[test]
fn zero_threads_is_an_error() {
    let mut s = Scenario::paper(SupportCase::Edges, 600.0);
    s.threads = 0;
    let e = Simulation::new(&s).err().expect("an error").to_string();
    assert!(e.contains("threads"), "{e}");
}

#[test]
fn the_vector_path_gives_the_files_of_the_baseline_path() {
    let dir = std::env::temp_dir().join(format!("maille-simd-{}", std::process::id()));
    let mut histories = Vec::new();
    for path in ["baseline", "auto"] {
        let out = dir.join(path);
        let status = std::process::Command::new(env!("CARGO_BIN_EXE_maille"))
            .args(["run", "--nodes", "41", "--quiet", "--out"])
            .arg(&out)
            .env("MAILLE_SIMD", path)
            .output()
            .unwrap();
        assert!(
            status.status.success(),
            "{}",
            String::from_utf8_lossy(&status.stderr)
        );
        histories.push(std::fs::read_to_string(out.join("history.csv")).unwrap());
    }
    assert!(histories[0].lines().count() > 20);
    assert!(
        histories[0] == histories[1],
        "the AVX2 and baseline histories differ"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
