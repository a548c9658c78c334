//! Every golden file through `check_golden_file`, which must pass.

mod common;

fn check(name: &str) {
    let Some(path) = common::shared_file(&format!("golden/{name}")) else {
        return;
    };
    let report = sim::check_golden_file(&path).expect("golden file readable");
    println!("{report}");
    assert!(report.passed(), "{report}");
}

#[test]
fn geometry_cases() {
    check("geometry_cases.json");
}

#[test]
fn womd_example_log() {
    check("womd_example_log.json");
}

#[test]
fn womd_one_scenario() {
    check("womd_one_scenario.json");
}
