"""fggrl: Free Gait Generation with Reinforcement Learning for a six-legged robot.

Erden & Leblebicioglu, "Free gait generation with reinforcement learning for a six-legged robot".
Layers, each knowing only those below it:
  fggrl.model     states, stepping, stability geometry, exhaustive tables (pure, no I/O)
  fggrl.kernel    the rules of sections 3-5 compiled (free state generation, the utility table, selection,
                  rewards) and the interpreter of compiled machines (pure, seeded)
  fggrl.runtime   leg and supervisor machines (events), their loader and compiler
  fggrl.backends, fggrl.log   simulated / serial robots, MCAP log
  fggrl.cli       the command line
"""

__version__ = "0.1.0"
