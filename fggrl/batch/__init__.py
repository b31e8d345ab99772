"""The batch engine: many episodes on the precomputed tables, no per-event machinery."""
