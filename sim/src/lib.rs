//! The simulator stage: builds a Waymax-style state from a [`womd::Scenario`], steps it, and computes metrics.
