//! `maille v50`: the ballistic limit of a scenario's first projectile, with its refusals as JSON under `--json`.

use super::*;

/// The arguments of `maille v50`.
#[derive(clap::Args)]
pub struct V50Args {
    /// A scenario file; without it, the paper's case of --supports.
    pub scenario: Option<PathBuf>,
    /// Support case, without a scenario file (default: edges).
    #[arg(long, value_enum, conflicts_with = "scenario")]
    pub supports: Option<SupportsArg>,
    /// A speed the sheet stops, m/s.
    #[arg(long, default_value_t = 200.0)]
    pub from: f64,
    /// A speed that goes through, m/s.
    #[arg(long, default_value_t = 900.0)]
    pub to: f64,
    /// Bisect until the bracket is this narrow, m/s.
    #[arg(long, default_value_t = 1.0)]
    pub resolution: f64,
    /// Runs above the bracket for the fit.
    #[arg(long, default_value_t = 6)]
    pub fit_points: usize,
    /// Nodes per side of the sheet (default: the scenario's).
    #[arg(long)]
    pub nodes: Option<usize>,
    /// Print the result as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// `maille v50`.
pub fn v50(args: V50Args) -> Result<Ended> {
    let V50Args {
        scenario,
        supports,
        from,
        to,
        resolution,
        fit_points,
        nodes,
        json,
    } = args;
    let search = || -> Result<maille::sweep::BallisticLimit> {
        let mut base = match &scenario {
            Some(path) => load(path)?,
            None => Scenario::paper(SupportsArg::case(supports), 600.0),
        };
        if let Some(n) = nodes {
            base.sheet.nodes_per_side = n;
            base.validate()?;
        }
        let _stepping = Stepping::start();
        Ok(maille::sweep::ballistic_limit(
            &base,
            from,
            to,
            resolution,
            fit_points,
            &STOP,
            |r| {
                if !json {
                    eprintln!(
                        "maille v50: {:7.2} m/s: {:<10} residual {:8.2} m/s ({:.1} s)",
                        r.speed_m_s, r.outcome, r.residual_m_s, r.wall_time_s
                    );
                }
            },
        )?)
    };
    let limit = match search() {
        Ok(limit) => limit,
        Err(e) if json => {
            // A JSON reader gets an object either way.
            println!("{}", serde_json::json!({ "error": format!("{e:#}") }));
            return Err(e);
        }
        Err(e) => return Err(e),
    };
    if json {
        println!("{}", serde_json::to_string_pretty(&limit)?);
    } else {
        println!(
            "V50 = {:.2} m/s (bracket {:.2} to {:.2} m/s, {} runs, {:.1} s of runs){}",
            limit.v50_m_s,
            limit.bracket_m_s.0,
            limit.bracket_m_s.1,
            limit.runs.len(),
            limit.wall_time_s,
            if limit.interrupted {
                "; interrupted: the bracket so far"
            } else {
                ""
            }
        );
        match limit.fit {
            Some(f) => println!(
                "Lambert–Jonas: v_bl = {:.2} m/s, a = {:.4}, p = {:.3}, rms residual {:.2} m/s",
                f.v_bl_m_s, f.a, f.p, f.rms_m_s
            ),
            None => println!("Lambert–Jonas: fewer than three runs through, no fit"),
        }
    }
    if limit.interrupted {
        return Ok(Ended::Interrupted);
    }
    Ok(Ended::Done)
}
