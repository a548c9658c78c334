//! The study's eight agents: one table (name, BC term, how batches are sampled, family and
//! scale) that training, the results table and the analysis all read.

use crate::scoreset::{Level, ScoreKind};

/// How an agent's batches are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sampling {
    /// Every transition equally likely (the CQL and CQL+BC baselines).
    Uniform,
    /// In proportion to a criticality score at one scale.
    Scores(ScoreKind, Level),
}

/// One of the study's agents.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AgentDef {
    /// The agent's name as published (`CQL`, `CQL+BC`, `CQL-H`, …).
    pub name: &'static str,
    /// Whether the actor loss has the BC term (λ ramp).
    pub bc: bool,
    /// How its training batches are drawn.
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
    name.parse::<Agent>().ok().map(Agent::def)
}

/// One of the study's eight agents, as configs and the command line name it (`CQL+BC`,
/// `CQL-ARS`, …): parsed once where it is read, an unknown name refused with the allowed
/// ones. Serialised by its name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Agent {
    /// `CQL`.
    Cql,
    /// `CQL+BC`.
    CqlBc,
    /// `CQL-H`.
    CqlH,
    /// `CQL-HS`.
    CqlHs,
    /// `CQL-E`.
    CqlE,
    /// `CQL-ES`.
    CqlEs,
    /// `CQL-AR`.
    CqlAr,
    /// `CQL-ARS`.
    CqlArs,
}

impl Agent {
    /// Every agent, in the published table's order (that of [`AGENTS`]).
    pub const ALL: [Agent; 8] = [
        Agent::Cql,
        Agent::CqlBc,
        Agent::CqlH,
        Agent::CqlHs,
        Agent::CqlE,
        Agent::CqlEs,
        Agent::CqlAr,
        Agent::CqlArs,
    ];

    /// Its row of the agent table.
    pub fn def(self) -> &'static AgentDef {
        &AGENTS[self as usize]
    }

    /// Its name in configs, tables and outputs.
    pub fn name(self) -> &'static str {
        self.def().name
    }
}

/// A name that is not one of the study's agents.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown agent `{name}` (agents: {})", agent_names().join(", "))]
pub struct UnknownAgent {
    /// The name given.
    pub name: String,
}

impl std::str::FromStr for Agent {
    type Err = UnknownAgent;

    fn from_str(s: &str) -> Result<Self, UnknownAgent> {
        Agent::ALL
            .into_iter()
            .find(|a| a.name() == s)
            .ok_or_else(|| UnknownAgent {
                name: s.to_string(),
            })
    }
}

impl std::fmt::Display for Agent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl serde::Serialize for Agent {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> serde::Deserialize<'de> for Agent {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        name.parse().map_err(serde::de::Error::custom)
    }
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

    #[test]
    fn every_agent_names_its_own_row_and_parses_back_from_its_name() {
        for (i, a) in Agent::ALL.into_iter().enumerate() {
            assert_eq!(a as usize, i);
            assert_eq!(a.def(), &AGENTS[i]);
            assert_eq!(a.name().parse::<Agent>(), Ok(a));
            assert_eq!(a.to_string(), AGENTS[i].name);
        }
        let err = "CQL-X".parse::<Agent>().unwrap_err().to_string();
        assert!(
            err.contains("unknown agent `CQL-X`") && err.contains("CQL-ARS"),
            "{err}"
        );
        assert_eq!(
            "cql+bc".parse::<Agent>(),
            Err(UnknownAgent {
                name: "cql+bc".into()
            })
        );
    }
}
