//! `orchestrator sim ...`: checks of the native simulator.

use std::process::ExitCode;

use anyhow::Context;

use crate::cli::CheckGoldenArgs;

/// Runs every golden file through the simulator's check; exit 1 when any field is beyond tolerance.
pub fn check_golden(args: &CheckGoldenArgs) -> anyhow::Result<ExitCode> {
    let mut all_passed = true;
    for path in &args.files {
        let report =
            sim::check_golden_file(path).with_context(|| format!("checking {}", path.display()))?;
        print!("{report}");
        all_passed &= report.passed();
    }
    println!(
        "{}",
        if all_passed {
            "golden check: PASS"
        } else {
            "golden check: FAIL"
        }
    );
    Ok(if all_passed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
