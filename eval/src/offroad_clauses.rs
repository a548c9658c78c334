//! Which clause of the study protocol's off-road rule fires, per agent: the share of episodes
//! in which each clause held at some step, pooled over seeds and scenarios. The rule flags a
//! step when any clause holds, so the clause shares overlap; "edge only" counts episodes
//! flagged by the edge / solid-line clause alone, the clause ordinary driving trips most
//! (a wheel over a solid line).

use std::fmt::Write;

use crate::metrics::{Metric, Protocol};
use crate::EpisodeRecord;

/// One agent's clause counts.
#[derive(Debug, Clone, PartialEq)]
pub struct ClauseRow {
    /// The agent's name.
    pub agent: String,
    /// Study-protocol episodes with a clause record (simulated ones).
    pub episodes: usize,
    /// Of those, episodes the study protocol flags off-road.
    pub offroad: usize,
    /// Episodes in which each clause fired, in [`OffroadClauses::NAMES`] order.
    pub fired: [usize; 3],
    /// Episodes flagged by the edge / solid-line clause and no other.
    pub edge_only: usize,
}

/// The rows, agents in the order they first appear in `records`.
pub fn clause_rows(records: &[EpisodeRecord]) -> Vec<ClauseRow> {
    let mut rows: Vec<ClauseRow> = Vec::new();
    for r in records.iter().filter(|r| r.protocol == Protocol::Study) {
        let Some(c) = r.offroad_clauses else {
            continue;
        };
        let i = match rows.iter().position(|row| row.agent == r.agent) {
            Some(i) => i,
            None => {
                rows.push(ClauseRow {
                    agent: r.agent.clone(),
                    episodes: 0,
                    offroad: 0,
                    fired: [0; 3],
                    edge_only: 0,
                });
                rows.len() - 1
            }
        };
        let row = &mut rows[i];
        row.episodes += 1;
        row.offroad += usize::from(r.value(Metric::OffroadRate) == Some(1.0));
        let steps = c.first_steps();
        for (n, t) in row.fired.iter_mut().zip(steps) {
            *n += usize::from(t.is_some());
        }
        row.edge_only += usize::from(matches!(steps, [None, Some(_), None]));
    }
    rows
}

fn pct(k: usize, n: usize) -> String {
    if n == 0 {
        "–".into()
    } else {
        format!("{:.1}", 100.0 * k as f64 / n as f64)
    }
}

/// The markdown section: one row per agent.
pub fn clause_markdown(rows: &[ClauseRow]) -> String {
    let mut s = String::from(
        "Study protocol, all evaluation episodes pooled over seeds. A step is off-road when (a) the nearest \
         lane-centre point is farther than 5 m, (b) a road-edge or solid-line point is nearer than 0.5 m, or \
         (c) a corner of the SDC's box is farther than 2.5 m from every lane-centre point; the columns give \
         the share of episodes in which each clause held at some step (they overlap), and the share flagged \
         by (b) alone. The `Expert (log)` row is the logged human driver: what it shows is the rule firing \
         on ordinary driving. First steps per episode: `episodes.csv`, `offroad_<clause>_step`.\n\n\
         | agent | episodes | off-road (%) | (a) lane centre > 5 m (%) | (b) edge / solid line < 0.5 m (%) | (c) corner > 2.5 m (%) | (b) alone (%) |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} |",
            r.agent,
            r.episodes,
            pct(r.offroad, r.episodes),
            pct(r.fired[0], r.episodes),
            pct(r.fired[1], r.episodes),
            pct(r.fired[2], r.episodes),
            pct(r.edge_only, r.episodes),
        );
    }
    if let Some(e) = rows
        .iter()
        .find(|r| r.agent == crate::policy::EXPERT_LOG_NAME)
    {
        let _ = write!(
            s,
            "\nThe logged expert is flagged in {} of {} episodes ({} %)",
            e.offroad,
            e.episodes,
            pct(e.offroad, e.episodes)
        );
        s += if e.offroad == 0 {
            ": on these scenes the rule does not fire on human driving.\n"
        } else {
            ": that share of every agent's study off-road rate can be the rule firing on \
             ordinary driving, not a policy error.\n"
        };
    }
    s
}
