//! `dualrub cases [--out DIR]`: runs the paper's nine cases (docs/model.md §6)
//! and writes one report page summarising each case's band (like the
//! paper's Section 6.3): `DIR/report.md` with the figures of every case in
//! `DIR/caseN/` (`bounds.csv`, `uq.json`, `uq_r_h.png`, `uq_r_l.png`, …),
//! all one output set (switched in together, see [`crate::output`]).

use std::io::Write;
use std::path::PathBuf;

use crate::cmd::ModelArgs;
use crate::error::HostError;
use crate::output::OutputSet;
use crate::uq::run::{report, run_surrogate, stage_uq};
use crate::uq::{interval, output, IntervalModel, UqSettings};

/// Arguments of `dualrub cases`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR", default_value = "out/cases")]
    pub out: PathBuf,
    /// The rotor.
    #[command(flatten)]
    pub model: ModelArgs,
}

/// Runs `dualrub cases`.
pub fn run(args: &Args, out: &mut dyn Write) -> Result<(), HostError> {
    let model = args.model.load()?;
    let mut top = OutputSet::new(&args.out)?;
    let mut md = String::from(
        "# Interval responses of the rub-impact dual rotor: the nine cases\n\n\
         Chebyshev total-degree surrogate by improved collocation with polar angle \
         interpolation (Fu et al. 2022, Sections 4-6). Red band: surrogate range; blue: \
         deterministic response; dashed: clearance. Band widths are the largest \
         (rho_hi - rho_lo)/A_scale in each polar sector (0: start, 1: first peak, 2: between \
         the peaks, 3: second peak, 4: end), in micrometres.\n\n\
         | case | uncertain | n | q | sweeps | time [s] | r_h widths per sector [um] | r_l widths per sector [um] |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    let mut sections = String::new();
    // Case n's files and plots are staged on a second thread while case
    // n + 1 computes: the staging (≈ 0.37 s a case, mostly the PNG plots)
    // is serial, and the sweeps leave a core idle between their batches.
    // The output set is still switched in only after every case succeeded.
    let settings = &UqSettings::default();
    std::thread::scope(|sc| -> Result<(), HostError> {
        let (tx, rx) = std::sync::mpsc::channel::<(u32, crate::uq::UqResult)>();
        let top = &mut top;
        let (md, sections) = (&mut md, &mut sections);
        let stager = sc.spawn(move || -> Result<(), HostError> {
            for (n, res) in rx {
                top.set_prefix(&format!("case{n}"));
                stage_uq(top, &res, Some(n), settings.seed, true)?;
                top.set_prefix("");
                let w = |k: usize| {
                    output::sector_widths(&res.nominal.layouts[k], &res.bounds[k])
                        .iter()
                        .map(|v| format!("{:.1}", v * 1e6))
                        .collect::<Vec<_>>()
                        .join(" / ")
                };
                md.push_str(&format!(
                    "| {n} | {} | {} | {} | {} | {:.2} | {} | {} |\n",
                    interval::describe(&res.space.vars),
                    res.space.dim(),
                    res.order,
                    res.points.len(),
                    res.timings.total_s,
                    w(0),
                    w(1)
                ));
                sections.push_str(&format!(
                    "## Case {n}: {}\n\n![case {n} r_h](case{n}/uq_r_h.png)\n\n![case {n} r_l](case{n}/uq_r_l.png)\n\n```\n{}\n```\n\n",
                    interval::describe(&res.space.vars),
                    report(&res)
                ));
            }
            Ok(())
        });
        let computed = (|| -> Result<(), HostError> {
            for n in 1..=9u32 {
                let space = IntervalModel::new(*model.params(), interval::case(n)?)?;
                let res = run_surrogate(&space, settings)?;
                writeln!(
                    out,
                    "case {n}: {} ({:.2} s)",
                    interval::describe(&space.vars),
                    res.timings.total_s
                )
                .map_err(HostError::Output)?;
                if tx.send((n, res)).is_err() {
                    // The stager stopped on an error: it is reported below.
                    break;
                }
            }
            Ok(())
        })();
        drop(tx);
        let staged = stager.join().unwrap_or_else(|_| {
            Err(HostError::Output(std::io::Error::other(
                "the staging thread of `cases` panicked",
            )))
        });
        computed.and(staged)
    })?;
    md.push('\n');
    md.push_str(&sections);
    top.stage("report.md", md.as_bytes())?;
    let written = top.commit()?;
    writeln!(
        out,
        "wrote {} files; report {}",
        written.len(),
        args.out.join("report.md").display()
    )
    .map_err(HostError::Output)?;
    Ok(())
}
