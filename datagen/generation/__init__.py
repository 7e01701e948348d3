"""Making datasets, and the only home of Ray actors: the plan (pure), the replica job, evaluation
sets, the generation job, its output lock and the engine's provenance."""
