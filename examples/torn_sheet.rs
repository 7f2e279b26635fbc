//! A sheet that tears widely — 41 × 41 at the paper's spacing, a tenth of
//! its rupture strain, struck at 600 m/s for 2400 steps — with ruptured links
//! dropped from the link pass (`on`, the default) or kept in it (`off`).
//! Under callgrind the two give README's compaction figure:
//!
//! ```sh
//! cargo build --release --example torn_sheet
//! valgrind --tool=callgrind ./target/release/examples/torn_sheet on
//! valgrind --tool=callgrind ./target/release/examples/torn_sheet off
//! ```

use maille::studies::GridImpact;

fn main() -> Result<(), maille::MailleError> {
    let compaction = match std::env::args().nth(1).as_deref() {
        None | Some("on") => true,
        Some("off") => false,
        Some(other) => {
            eprintln!("torn_sheet: `{other}` is not allowed: `on` or `off`");
            std::process::exit(2);
        }
    };
    let mut run = GridImpact {
        compaction,
        ..GridImpact::torn(41)
    }
    .start()?;
    run.steps(2400)?;
    let sheet = &run.sheet;
    println!(
        "compaction {}: {} of {} links broken, {} in the link pass; projectile at {:.1} m/s",
        if compaction { "on" } else { "off" },
        sheet.totals().broken_links,
        sheet.network().links().len(),
        sheet.links_in_pass(),
        run.ball.linvel.z
    );
    Ok(())
}
