"""Ray launcher of the orchestrator's stages (docs/cluster.md): `python -m cluster.run_suite`."""
