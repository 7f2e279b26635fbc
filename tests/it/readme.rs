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
