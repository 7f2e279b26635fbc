//! README's plugin section is `examples/quickstart.rs` as it is, and it
//! compiles and runs: a new user copying it gets a working scene.

#[path = "../../examples/quickstart.rs"]
mod quickstart;

#[test]
fn readme_plugin_section_is_the_quickstart_example_and_runs() {
    let readme = include_str!("../../README.md");
    let example = include_str!("../../examples/quickstart.rs");
    assert!(
        readme.contains(&format!("```rust\n{example}```")),
        "README's plugin block differs from examples/quickstart.rs: paste the file"
    );
    quickstart::main().unwrap();
}

#[path = "../../examples/game_scene.rs"]
#[allow(dead_code)] // (its `main` and frame times are the example's own)
mod game_scene;

/// `examples/game_scene.rs` on a 7² banner for 6 frames: the bullet meets
/// the hanging banner 2 m from the camera, the first frame draws all
/// `2·(n − 1)²` triangles, the events count every broken link, and the
/// banner stays a finite body near its pins.
#[test]
fn the_game_scene_runs_on_a_small_banner() {
    let o = game_scene::run(7, 6, 0.05, false).unwrap();
    let ray = o.first_ray.expect("the bullet met the banner");
    assert!((ray - 2.0).abs() < 1e-9, "{ray}");
    assert_eq!(o.triangles.0, 2 * 6 * 6);
    assert_eq!(o.ruptures_from_events, o.broken_links);
    assert!(
        o.lowest.is_finite() && (o.lowest - 1.0).abs() < 0.5,
        "{}",
        o.lowest
    );
}

/// README's 10 g ball (`BALL_KG=0.01`): the large step's start once put a
/// node its move took into another part of the sheet back where it was,
/// which the ball was moving onto, and Newton began inside the ball's
/// barrier at every step (stopped at 0.039 s, in frame 3, "did not
/// converge even at 1e-7 s"). Now the start is cleared of the bodies again.
#[test]
fn a_light_ball_at_the_game_banner_does_not_stall_the_large_step() {
    let o = game_scene::run(15, 4, 0.01, false).unwrap();
    assert_eq!(o.triangles.0, 2 * 14 * 14);
    assert!(
        o.lowest.is_finite() && (o.lowest - 1.0).abs() < 0.5,
        "{}",
        o.lowest
    );
}
