"""Seeded randomness shared by every path that must give the same trajectory for the same seed.

One episode draws from one stream of uniforms on [0, 1) taken in blocks from a
``numpy.random.Generator``; the batch engine and the event-driven runtime consume it in the
same order, so they agree draw for draw.
"""

from __future__ import annotations

import numpy as np

BLOCK = 2048


class Uniforms:
    __slots__ = ("_gen", "_buf", "_i", "drawn")

    def __init__(self, generator: np.random.Generator):
        self._gen = generator
        self._buf: list[float] = []
        self._i = 0
        self.drawn = 0

    def __call__(self) -> float:
        i = self._i
        if i == len(self._buf):
            self._buf = self._gen.random(BLOCK).tolist()
            i = 0
        self._i = i + 1
        self.drawn += 1
        return self._buf[i]

    def choice_index(self, weights) -> int:
        """Index drawn with probability proportional to ``weights`` (all > 0)."""
        total = 0.0
        for w in weights:
            total += w
        x = self() * total
        acc = 0.0
        last = len(weights) - 1
        for k, w in enumerate(weights):
            acc += w
            if x < acc:
                return k
        return last


def episode_seeds(seed: int, episodes: int) -> list[np.random.SeedSequence]:
    """Per-episode seeds derived from one run seed: the same whatever the number of processes."""
    return np.random.SeedSequence(seed).spawn(episodes)


def uniforms_for(seed) -> Uniforms:
    if not isinstance(seed, np.random.SeedSequence):
        seed = np.random.SeedSequence(seed)
    return Uniforms(np.random.Generator(np.random.PCG64(seed)))
