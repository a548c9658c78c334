//! End-to-end: `orchestrator run-suite` from nothing to the results table, on a tiny
//! synthetic suite (`tests/suite-tiny.yaml`), and its resumption after a kill.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const AGENTS: [&str; 8] = [
    "CQL", "CQL+BC", "CQL-H", "CQL-HS", "CQL-E", "CQL-ES", "CQL-AR", "CQL-ARS",
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn suite(work: &Path, results: &Path) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_orchestrator"));
    cmd.current_dir(root())
        .arg("run-suite")
        .arg("--config")
        .arg(root().join("tests/suite-tiny.yaml"))
        .arg("--work-dir")
        .arg(work)
        .arg("--results-dir")
        .arg(results)
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    cmd
}

/// `orchestrator ARGS… --config tiny --work-dir work`: a stage command on the suite's cache.
fn stage(work: &Path, args: &[&str]) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_orchestrator"));
    cmd.current_dir(root())
        .args(args)
        .arg("--config")
        .arg(root().join("tests/suite-tiny.yaml"))
        .arg("--work-dir")
        .arg(work)
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    cmd
}

/// Every file under `dir` with its modification time.
fn stamps(dir: &Path) -> Vec<(PathBuf, std::time::SystemTime)> {
    let mut out: Vec<_> = walk(dir)
        .into_iter()
        .map(|p| {
            let t = std::fs::metadata(&p).unwrap().modified().unwrap();
            (p, t)
        })
        .collect();
    out.sort();
    out
}

fn split(line: &str) -> Vec<String> {
    line.split(',').map(str::to_string).collect()
}

#[test]
fn suite_writes_a_complete_table_and_resumes_after_a_kill() {
    let tmp = tempfile::tempdir().unwrap();
    let (work_a, res_a) = (tmp.path().join("a/runs"), tmp.path().join("a/results"));
    // The stages one by one first (featurize, score, one agent's training), in the suite's
    // cache: run-suite then reuses what they wrote, untouched, and the results below (compared
    // with a killed and resumed suite) are the same as if it had run them itself.
    for args in [
        &["featurize"][..],
        &["score", "--all"],
        &["train", "--agent", "CQL-H", "--seed", "0"],
    ] {
        assert!(
            stage(&work_a, args).status().unwrap().success(),
            "orchestrator {args:?} failed"
        );
    }
    let staged = stamps(&work_a);
    assert!(
        staged
            .iter()
            .any(|(p, _)| p.ends_with("CQL-H/seed-0/final.safetensors")),
        "`train` wrote its run into the suite's cache"
    );
    // The two real WOMD records as an extra evaluation set, when the shared data is here.
    let real = features::testing::shared_file("data/womd");
    let mut first = suite(&work_a, &res_a);
    if let Some(real) = &real {
        first
            .arg("--eval-set")
            .arg(format!("womd={}", real.display()));
    }
    let status = first.status().unwrap();
    assert!(status.success(), "run-suite failed");
    if real.is_some() {
        check_eval_set(&res_a.join("womd"), &res_a);
    }
    let after = stamps(&work_a);
    for (path, when) in &staged {
        let now = after.iter().find(|(p, _)| p == path).map(|(_, t)| t);
        assert_eq!(now, Some(when), "run-suite rewrote {}", path.display());
    }

    // The table: published columns, all agents and both protocols, no NaN.
    let table = std::fs::read_to_string(res_a.join("table.csv")).unwrap();
    let mut lines = table.lines();
    let header = split(lines.next().unwrap());
    let published = std::fs::read_to_string(root().join("results/paper_table.csv")).unwrap();
    let published_header = split(published.lines().next().unwrap());
    assert_eq!(
        header[..published_header.len()],
        published_header[..],
        "published columns first, in order"
    );
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("column {name}"))
    };
    let rows: Vec<Vec<String>> = lines.map(split).collect();
    let present: BTreeSet<(String, String)> = rows
        .iter()
        .map(|r| (r[col("agent")].clone(), r[col("protocol")].clone()))
        .collect();
    for agent in AGENTS.iter().chain(&["Expert (log)", "Constant velocity"]) {
        for protocol in ["waymax", "study"] {
            assert!(
                present.contains(&(agent.to_string(), protocol.to_string())),
                "{agent} / {protocol} missing"
            );
        }
    }
    assert!(!table.to_lowercase().contains("nan"), "no NaN in the table");
    for r in &rows {
        assert_eq!(r.len(), header.len(), "ragged row {r:?}");
        if r[col("stratum")] == "total" {
            assert_eq!(
                r[col("episodes")].parse::<usize>().unwrap(),
                16 * r[col("seeds")].parse::<usize>().unwrap(),
                "every agent is evaluated on the same 16 episodes of the evaluation corpus"
            );
        }
    }
    // The strata: the evaluation corpus over-samples events (half of 16, at least 4).
    let strata: BTreeSet<&str> = rows.iter().map(|r| r[col("stratum")].as_str()).collect();
    assert_eq!(strata, BTreeSet::from(["event", "mundane", "total"]));
    let events = rows
        .iter()
        .find(|r| r[col("stratum")] == "event" && r[col("seed")] == "0")
        .map(|r| r[col("episodes")].parse::<usize>().unwrap())
        .unwrap();
    assert!((4..16).contains(&events), "{events} event episodes");
    let expert: Vec<&Vec<String>> = rows
        .iter()
        .filter(|r| r[col("agent")] == "Expert (log)" && r[col("protocol")] == "waymax")
        .collect();
    let rate = |r: &Vec<String>, c: &str| r[col(c)].parse::<f64>().unwrap();
    assert!(expert
        .iter()
        .all(|r| rate(r, "collision_rate_pct") == 0.0 && rate(r, "offroad_rate_pct") == 0.0));
    for f in [
        "comparison.csv",
        "effects.csv",
        "summary.csv",
        "report.md",
        "episodes.csv",
        "config.yaml",
        "safety_bars_study.png",
        "radar_waymax.png",
        "effects_forest.png",
        "performance_profile.png",
        "sensitivity-idm/table.csv",
        "sensitivity-idm/effects.csv",
        "checkpoint-best_validation/table.csv",
        "checkpoint-best_validation/effects.csv",
        "curves_CQL.png",
        "curves_CQL_BC.png",
    ] {
        assert!(res_a.join(f).exists(), "{f} written");
    }
    // The report names the commit the binary was built from (orchestrator/build.rs).
    let report = std::fs::read_to_string(res_a.join("report.md")).unwrap();
    for section in [
        "## Paired effects against CQL+BC",
        "## Findings",
        "stratum `event`",
        "## Sensitivity: sim agents `idm`",
        "## Sensitivity: checkpoint `best_validation`",
        "## Convergence and seed stability (closed-loop validation)",
    ] {
        assert!(report.contains(section), "report has {section}");
    }
    check_gallery_and_page(&res_a, &report);
    let effects = std::fs::read_to_string(res_a.join("effects.csv")).unwrap();
    // Six curated agents × 2 protocols × 3 strata × 10 outcomes, plus the header.
    assert_eq!(effects.lines().count(), 1 + 6 * 2 * 3 * 10);
    let revision = env!("ORCHESTRATOR_GIT_REVISION");
    assert!(
        report.contains(&format!("built from git revision {revision};")),
        "report header names revision {revision}"
    );

    // Kill a second run in the middle of training, then run it again.
    let (work_b, res_b) = (tmp.path().join("b/runs"), tmp.path().join("b/results"));
    let mut child = suite(&work_b, &res_b).spawn().unwrap();
    let start = Instant::now();
    let killed_mid_training = loop {
        let checkpoints = std::fs::read_dir(&work_b)
            .into_iter()
            .flatten()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with("agents-"))
            .flat_map(|e| walk(&e.path()))
            .filter(|p| p.ends_with("checkpoint.safetensors"))
            .count();
        if checkpoints >= 3 {
            child.kill().unwrap();
            break true;
        }
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success());
            break false;
        }
        assert!(
            start.elapsed() < Duration::from_secs(1200),
            "run-suite took too long"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    let _ = child.wait();
    assert!(
        killed_mid_training,
        "the run finished before it could be killed"
    );
    assert!(
        !res_b.join("table.csv").exists(),
        "the killed run wrote no table"
    );
    assert!(
        suite(&work_b, &res_b).status().unwrap().success(),
        "resumed run-suite failed"
    );
    for f in [
        "table.csv",
        "comparison.csv",
        "episodes.csv",
        "checkpoint-best_validation/table.csv",
    ] {
        let a = std::fs::read_to_string(res_a.join(f)).unwrap();
        let b = std::fs::read_to_string(res_b.join(f)).unwrap();
        assert!(
            a == b,
            "{f} of the resumed run differs from the uninterrupted run"
        );
    }
    // The gallery is drawn from the same episodes: the same files, byte for byte.
    let gallery = |res: &Path| -> Vec<(PathBuf, Vec<u8>)> {
        let mut files: Vec<(PathBuf, Vec<u8>)> = walk(&res.join("gallery"))
            .into_iter()
            .map(|p| {
                (
                    p.strip_prefix(res).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                )
            })
            .collect();
        files.sort();
        files
    };
    let (gallery_a, gallery_b) = (gallery(&res_a), gallery(&res_b));
    assert_eq!(
        gallery_a.iter().map(|f| &f.0).collect::<Vec<_>>(),
        gallery_b.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for ((path, a), (_, b)) in gallery_a.iter().zip(&gallery_b) {
        assert!(a == b, "{} differs after the resume", path.display());
    }
    // Every run's curves, closed-loop validation included, are those of the uninterrupted run
    // (keyed by `<agent>/seed-<n>`: the agents folder's key holds the work folder's path).
    let curves = |work: &Path| -> Vec<(PathBuf, String)> {
        let mut out: Vec<(PathBuf, String)> = walk(work)
            .into_iter()
            .filter(|p| p.ends_with("curves.csv"))
            .map(|p| {
                let text = std::fs::read_to_string(&p).unwrap();
                let run = p.parent().unwrap();
                let agent = run.parent().unwrap().file_name().unwrap();
                (Path::new(agent).join(run.file_name().unwrap()), text)
            })
            .collect();
        out.sort();
        out
    };
    let (curves_a, curves_b) = (curves(&work_a), curves(&work_b));
    assert_eq!(curves_a.len(), 8, "one curves.csv per agent");
    for ((run, a), (_, b)) in curves_a.iter().zip(&curves_b) {
        assert!(
            a == b,
            "curves.csv of {} differs after the resume",
            run.display()
        );
    }
    assert_eq!(
        curves_a.iter().map(|c| &c.0).collect::<Vec<_>>(),
        curves_b.iter().map(|c| &c.0).collect::<Vec<_>>()
    );
    for (path, text) in &curves_a {
        let header = split(text.lines().next().unwrap());
        let rows: Vec<Vec<String>> = text.lines().skip(1).map(split).collect();
        for (column, range) in [
            ("val_cl_collision_pct", 0.0..=100.0),
            ("val_cl_offroad_pct", 0.0..=100.0),
            ("val_cl_success_pct", 0.0..=100.0),
            ("val_cl_progression_m", -1e3..=1e3),
        ] {
            let c = header
                .iter()
                .position(|h| h == column)
                .unwrap_or_else(|| panic!("{} has no {column}", path.display()));
            // Validation at updates 0 and 20 of 40 and at the last (39).
            let values: Vec<f64> = rows.iter().filter_map(|r| r[c].parse().ok()).collect();
            assert_eq!(values.len(), 3, "{column} of {}", path.display());
            assert!(
                values.iter().all(|v| range.contains(v)),
                "{column} of {}: {values:?}",
                path.display()
            );
        }
    }
}

/// The failure gallery (every GIF it links decodes to one frame per simulated step) and
/// report.html, opened in headless Chromium where one is installed (required in CI).
fn check_gallery_and_page(results: &Path, report: &str) {
    assert!(
        report.contains("## Failure gallery"),
        "report has the gallery section"
    );
    let readme = std::fs::read_to_string(results.join("gallery/README.md")).unwrap();
    let gifs: Vec<&str> = readme
        .lines()
        .filter_map(|l| l.strip_prefix("!["))
        .filter_map(|l| l.rsplit_once("]("))
        .map(|(_, rest)| rest.trim_end_matches(')'))
        .collect();
    assert!(
        !gifs.is_empty(),
        "the tiny run's agents fail somewhere: {readme}"
    );
    for gif in &gifs {
        let bytes = std::fs::read(results.join("gallery").join(gif)).unwrap();
        let frames = render::decode::composite_frames(&bytes).unwrap();
        assert_eq!(frames.len(), 80, "{gif}: one frame per simulated step");
        let strip = results
            .join("gallery")
            .join(gif.replace(".gif", "-filmstrip.png"));
        assert!(strip.exists(), "{} written", strip.display());
        assert!(
            report.contains(&format!("(gallery/{gif})")),
            "report.md shows {gif}"
        );
    }
    assert!(
        readme.contains(".mcap"),
        "the first entry carries MCAP logs"
    );
    let page = results.join("report.html");
    assert!(page.exists(), "report.html written");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(
        !html.contains("http://") && !html.contains("https://"),
        "nothing from the network"
    );
    let Some(browser) = report_page::chromium::find() else {
        assert!(
            std::env::var("REPORT_BROWSER_REQUIRED").as_deref() != Ok("1"),
            "REPORT_BROWSER_REQUIRED is set but no Chromium was found (apt-get install chromium)"
        );
        println!("SKIPPED: the browser check of report.html: no Chromium at /usr/bin/chromium");
        return;
    };
    let shot = results.join("report-screenshot.png");
    let check = report_page::chromium::check_page(&browser, &page, &shot).unwrap();
    assert!(check.problems().is_empty(), "{:?}", check.problems());
    assert!(check.tables >= 10, "{check:?}");
    assert!(
        check.images >= 10 + gifs.len() && check.images_loaded == check.images,
        "{check:?}"
    );
    std::fs::remove_file(&shot).unwrap();
}

/// An evaluation set's folder: the same tables as the main evaluation on its 2 scenes, its
/// report opening with the agents against constant velocity, its gallery kept out of git.
fn check_eval_set(set: &Path, main: &Path) {
    let table = std::fs::read_to_string(set.join("table.csv")).unwrap();
    let header = split(table.lines().next().unwrap());
    let (agent, episodes) = (
        header.iter().position(|h| h == "agent").unwrap(),
        header.iter().position(|h| h == "episodes").unwrap(),
    );
    for a in AGENTS.iter().chain(&["Expert (log)", "Constant velocity"]) {
        assert!(
            table.lines().any(|l| split(l)[agent] == *a),
            "{a} in the set's table"
        );
    }
    assert!(table
        .lines()
        .skip(1)
        .all(|l| split(l)[episodes].parse::<usize>().unwrap() <= 2));
    let report = std::fs::read_to_string(set.join("report.md")).unwrap();
    let opening = report
        .find("## Against constant velocity and the logged driver")
        .expect("opening section");
    assert!(
        opening < report.find("## Results").unwrap(),
        "the report opens with it"
    );
    assert!(report.contains("| CQL-AR |") && report.contains("road-edge points of type 15/16"));
    for f in ["effects.csv", "report.html", "gallery/README.md"] {
        assert!(set.join(f).exists(), "{f} written for the set");
    }
    let ignore = std::fs::read_to_string(set.join("gallery/.gitignore")).unwrap();
    assert!(
        ignore.lines().any(|l| l == "*"),
        "a set's gallery is never committed"
    );
    let main_report = std::fs::read_to_string(main.join("report.md")).unwrap();
    assert!(
        main_report.contains("### Evaluation set `womd`"),
        "the main report names the set"
    );
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

#[test]
fn waymax_backend_without_waymax_says_how_to_install_it() {
    // A fresh venv of the project's Python with nothing in it.
    let tmp = tempfile::tempdir().unwrap();
    let venv = tmp.path().join("empty-venv");
    let status = Command::new(root().join(".venv/bin/python"))
        .args(["-m", "venv", "--without-pip"])
        .arg(&venv)
        .status()
        .unwrap();
    assert!(status.success());
    for args in [
        vec!["eval", "--data", "unused.tfrecord", "--out"],
        vec!["parity", "--data", "unused.tfrecord", "--out"],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_orchestrator"))
            .current_dir(root())
            .args(&args)
            .arg(tmp.path().join("out"))
            .args(["--backend", "waymax"].iter().filter(|_| args[0] == "eval"))
            .arg("--python")
            .arg(&venv)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{}: {stderr}", args[0]);
        for needle in [
            "git+https://github.com/waymo-research/waymax.git",
            "--backend native",
            "default",
        ] {
            assert!(
                stderr.contains(needle),
                "{}: missing `{needle}` in {stderr}",
                args[0]
            );
        }
    }
}
