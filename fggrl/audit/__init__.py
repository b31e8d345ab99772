"""Checking a run's evidence: ``check`` audits a log against the paper's rules without re-running it,
``replay`` re-runs it from the specs and seed stored in the log and compares event by event.
Both use the model layer only, never the runtime's internals."""
