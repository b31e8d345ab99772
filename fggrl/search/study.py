"""The one call of the search into the batch runner (the compiled interpreter): success counts of a Setup over seeded episodes.

Episode i of a run with seed S uses ``fggrl.rng.episode_seeds(S, N)[i]``, whatever the engine and
the number of processes, so a count depends only on the Setup, N and S.
"""

from __future__ import annotations

from fggrl.batch import runner
from fggrl.episode import Setup


def success_counts(setup: Setup, episodes: int, seed: int, jobs: int = 1) -> tuple[dict[str, int], dict]:
    """Successes per criterion and ``all`` (section 6) over ``episodes`` episodes of run seed ``seed``;
    and, for the epochs judged by their margin (A, C), the successes with the *mean* margin of their
    last steps judged instead (the other reading of the criterion, reported beside the literal one,
    never searched)."""
    return counts(runner.run([setup], episodes, seed, jobs)[0])


def counts(tally) -> tuple[dict[str, int], dict]:
    """The counts of ``success_counts`` from a Tally: literal, and with the mean margin for A and C."""
    literal = {k: tally.success[k] for k in tally.names}
    mean = {name: literal[name] + t.tail_above for name, t in tally.epochs.items() if t.kind == "margin-above"}
    return literal, mean
