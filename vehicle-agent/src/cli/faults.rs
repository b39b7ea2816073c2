//! `vehicle-agent faults`: the fault matrix over several seeds, printed as a table; exits
//! non-zero when a case fails. Argument parsing and printing only (the matrix is
//! `harness::faults`).

use crate::harness::faults::{cases, run_case, table};

/// Arguments of `vehicle-agent faults`.
#[derive(Debug, clap::Args)]
pub struct FaultsArgs {
    /// Seeds per case (1..=N).
    #[arg(long, default_value_t = 5)]
    pub seeds: u64,
    /// Only the cases whose names contain this.
    #[arg(long)]
    pub only: Option<String>,
}

/// Run the matrix and print it.
pub fn faults(args: FaultsArgs) -> anyhow::Result<()> {
    if args.seeds == 0 {
        anyhow::bail!("--seeds must be at least 1");
    }
    let seeds: Vec<u64> = (1..=args.seeds).collect();
    let mut results = Vec::new();
    for case in cases()
        .iter()
        .filter(|c| args.only.as_deref().is_none_or(|o| c.name.contains(o)))
    {
        eprintln!("{} ...", case.name);
        results.push(run_case(case, &seeds));
    }
    print!("{}", table(&results));
    let failed: Vec<&str> = results
        .iter()
        .filter(|r| !r.passed())
        .map(|r| r.name)
        .collect();
    if failed.is_empty() {
        Ok(())
    } else {
        anyhow::bail!("failed: {}", failed.join(", "))
    }
}
