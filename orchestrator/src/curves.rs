//! The report's training-curve figures: per agent, one line per seed, in panels for the
//! critic and actor losses and the closed-loop validation collision and success rates,
//! read from each seed's `curves.csv`.

use std::path::{Path, PathBuf};

use anyhow::Context;

use crate::stages::evaluate::TrainedRun;
use crate::stages::train::folder_name;

/// The seeds' run folders of one agent.
#[derive(Debug, Clone)]
pub struct AgentRuns {
    pub agent: String,
    /// (training seed, run folder), in seed order.
    pub runs: Vec<(u64, PathBuf)>,
}

/// The runs of `runs` grouped by agent, in the order agents first appear.
pub fn by_agent(runs: &[TrainedRun]) -> Vec<AgentRuns> {
    let mut out: Vec<AgentRuns> = Vec::new();
    for (agent, seed, dir) in runs {
        let run = (*seed, dir.clone());
        match out.iter_mut().find(|a| a.agent == *agent) {
            Some(a) => a.runs.push(run),
            None => out.push(AgentRuns {
                agent: agent.to_string(),
                runs: vec![run],
            }),
        }
    }
    for a in &mut out {
        a.runs.sort_by_key(|r| r.0);
    }
    out
}

/// The panels of the figure: (curves.csv column, panel title, y axis).
const PANELS: [(&str, &str, &str); 4] = [
    ("critic_loss", "Critic loss", "loss"),
    ("actor_loss", "Actor loss", "loss"),
    (
        crate::validation::COLUMNS[0],
        "Closed-loop validation collision",
        "collision (%)",
    ),
    (
        crate::validation::COLUMNS[2],
        "Closed-loop validation success",
        "success (%)",
    ),
];

/// The file name of `agent`'s figure.
pub fn figure_name(agent: &str) -> String {
    format!("curves_{}.png", folder_name(agent))
}

/// Draws `runs`' figure into `dir` ([`figure_name`]); returns its file name.
pub fn draw(dir: &Path, runs: &AgentRuns) -> anyhow::Result<String> {
    let mut texts = Vec::with_capacity(runs.runs.len());
    for (seed, run) in &runs.runs {
        let path = run.join("curves.csv");
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("reading {}", path.display()))?;
        texts.push((*seed, text));
    }
    let panels: Vec<plot::LinePanel> = PANELS
        .iter()
        .map(|(column, title, y_label)| plot::LinePanel {
            title: title.to_string(),
            y_label: y_label.to_string(),
            series: texts
                .iter()
                .map(|(seed, text)| plot::Series {
                    name: format!("seed {seed}"),
                    points: learn::train::curve_column(text, column),
                })
                .collect(),
        })
        .collect();
    let name = figure_name(&runs.agent);
    let title = format!("Training curves: {} (one line per seed)", runs.agent);
    plot::line_panels(&dir.join(&name), &title, "update", &panels)?;
    Ok(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_are_grouped_by_agent_in_seed_order_and_drawn_one_figure_each() {
        let tmp = tempfile::tempdir().unwrap();
        let run = |agent: &'static str, seed: u64| -> TrainedRun {
            let dir = tmp.path().join(format!("{}-{seed}", folder_name(agent)));
            std::fs::create_dir_all(&dir).unwrap();
            let text = format!(
                "step,critic_loss,actor_loss,{}\n0,1.0,-2.0,40\n5,0.5,-3.0,\n9,0.25,-4.0,{}\n",
                crate::validation::COLUMNS[0],
                30 + seed
            );
            std::fs::write(dir.join("curves.csv"), text).unwrap();
            (agent, seed, dir)
        };
        let runs = [run("CQL", 1), run("CQL+BC", 0), run("CQL", 0)];
        let grouped = by_agent(&runs);
        let names: Vec<(&str, Vec<u64>)> = grouped
            .iter()
            .map(|a| (a.agent.as_str(), a.runs.iter().map(|r| r.0).collect()))
            .collect();
        assert_eq!(names, vec![("CQL", vec![0, 1]), ("CQL+BC", vec![0])]);
        let out = tmp.path().join("report");
        std::fs::create_dir_all(&out).unwrap();
        for a in &grouped {
            let name = draw(&out, a).unwrap();
            assert_eq!(name, figure_name(&a.agent));
            assert!(out.join(&name).exists(), "{name}");
        }
        assert_eq!(figure_name("CQL+BC"), "curves_CQL_BC.png");
    }
}
