//! `maille check` and `maille init`: a scenario read and checked without running, and the commented template.

use super::*;

/// The arguments of `maille check`.
#[derive(clap::Args)]
pub struct CheckArgs {
    /// The scenario file.
    pub scenario: PathBuf,
}

/// `maille check`.
pub fn check(args: CheckArgs) -> Result<Ended> {
    let CheckArgs { scenario } = args;
    let (s, sim) = load_built(&scenario)?;
    print!("{}", maille::scenario::to_toml(&s));
    let sheet = sim.sheet();
    println!(
        "\n# {} nodes, {} links, {} fixed, {} in the contact region; critical step {:.3e} s, \
                 first step {:.3e} s; {} projectile(s)",
        sheet.network().nodes().len(),
        sheet.network().links().len(),
        sim.supports().map_or(0, |s| s.len()),
        sim.contact_region().len(),
        sheet.critical_time_step(),
        s.time_step.step_for(sheet),
        s.projectiles.len()
    );
    eprintln!("{}: ok", scenario.display());
    Ok(Ended::Done)
}

/// The arguments of `maille init`.
#[derive(clap::Args)]
pub struct InitArgs {
    /// Where (`-`: standard output).
    #[arg(default_value = "scenario.toml")]
    pub file: PathBuf,
    /// Overwrite an existing file.
    #[arg(long)]
    pub force: bool,
}

/// `maille init`.
pub fn init(args: InitArgs) -> Result<Ended> {
    let InitArgs { file, force } = args;
    if file.as_os_str() == "-" {
        print!("{}", maille::scenario::TEMPLATE);
    } else {
        if file.exists() && !force {
            anyhow::bail!("{} exists: pass --force to overwrite it", file.display());
        }
        std::fs::write(&file, maille::scenario::TEMPLATE)
            .with_context(|| format!("writing {}", file.display()))?;
        println!(
            "wrote {}: edit it, check it with `maille check {0}`, run it with `maille run {0}`",
            file.display()
        );
    }
    Ok(Ended::Done)
}
