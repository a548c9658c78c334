//! The study's eight agents: one table (name, BC term, how batches are sampled, family and
//! scale) that training, the results table and the analysis all read.

use crate::scoreset::{Level, ScoreKind};

/// How an agent's batches are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sampling {
    Uniform,
    /// In proportion to a criticality score at one scale.
    Scores(ScoreKind, Level),
}

/// One of the study's agents.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AgentDef {
    pub name: &'static str,
    /// Whether the actor loss has the BC term (λ ramp).
    pub bc: bool,
    pub sampling: Sampling,
}

/// Family of CQL and CQL+BC in the results table.
pub const BASELINE_FAMILY: &str = "baseline";

impl AgentDef {
    /// The published table's family: `baseline`, or the score family (`heuristic`,
    /// `uncertainty`, `behavior`).
    pub fn family(&self) -> &'static str {
        match self.sampling {
            Sampling::Uniform => BASELINE_FAMILY,
            Sampling::Scores(kind, _) => kind.family(),
        }
    }

    /// The sampling scale (`timestep`, `scenario`; empty for the baselines).
    pub fn scale(&self) -> &'static str {
        match self.sampling {
            Sampling::Uniform => "",
            Sampling::Scores(_, level) => level.name(),
        }
    }
}

const fn curated(name: &'static str, kind: ScoreKind, level: Level) -> AgentDef {
    AgentDef {
        name,
        bc: true,
        sampling: Sampling::Scores(kind, level),
    }
}

/// The study's eight agents, in the published table's order.
pub const AGENTS: [AgentDef; 8] = [
    AgentDef {
        name: "CQL",
        bc: false,
        sampling: Sampling::Uniform,
    },
    AgentDef {
        name: "CQL+BC",
        bc: true,
        sampling: Sampling::Uniform,
    },
    curated("CQL-H", ScoreKind::Heuristic, Level::Timestep),
    curated("CQL-HS", ScoreKind::Heuristic, Level::Scenario),
    curated("CQL-E", ScoreKind::Ensemble, Level::Timestep),
    curated("CQL-ES", ScoreKind::Ensemble, Level::Scenario),
    curated("CQL-AR", ScoreKind::Rarity, Level::Timestep),
    curated("CQL-ARS", ScoreKind::Rarity, Level::Scenario),
];

/// The agent called `name`, if it is one of [`AGENTS`].
pub fn agent(name: &str) -> Option<&'static AgentDef> {
    AGENTS.iter().find(|a| a.name == name)
}

/// The curated agents by family, (family, timestep agent, scenario agent), in table order.
pub fn families() -> Vec<(&'static str, &'static str, &'static str)> {
    let mut out: Vec<(&'static str, &'static str, &'static str)> = Vec::new();
    for a in &AGENTS {
        if let Sampling::Scores(_, Level::Timestep) = a.sampling {
            let scenario = AGENTS
                .iter()
                .find(|b| b.family() == a.family() && b.scale() == Level::Scenario.name())
                .map_or("", |b| b.name);
            out.push((a.family(), a.name, scenario));
        }
    }
    out
}

/// The eight names, in table order.
pub fn agent_names() -> Vec<&'static str> {
    AGENTS.iter().map(|a| a.name).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_names_each_curated_agent_as_its_score_does() {
        for a in &AGENTS {
            if let Sampling::Scores(kind, level) = a.sampling {
                assert_eq!(kind.agent(level), a.name);
                assert!(a.bc, "{} has the BC term", a.name);
            }
        }
        assert_eq!(
            agent("CQL").map(|a| (a.bc, a.family())),
            Some((false, "baseline"))
        );
        assert_eq!(
            agent("CQL-ES").map(|a| (a.family(), a.scale())),
            Some(("uncertainty", "scenario"))
        );
        assert_eq!(agent("CQL-X"), None);
        assert_eq!(
            families(),
            [
                ("heuristic", "CQL-H", "CQL-HS"),
                ("uncertainty", "CQL-E", "CQL-ES"),
                ("behavior", "CQL-AR", "CQL-ARS"),
            ]
        );
        assert_eq!(agent_names().len(), 8);
    }
}
