"""Seeded randomness shared by every path that must give the same trajectory for the same seed.

One episode draws from one stream of uniforms on [0, 1) taken in blocks from a
``numpy.random.Generator``; the event-driven runtime, the compiled interpreter and the tests' readable reference
(which calls the same Generator one draw at a time) consume it in the order docs/kernel.md
states, so they agree draw for draw.
"""

from __future__ import annotations

import numpy as np

BLOCK = 2048


class Uniforms:
    __slots__ = ("_gen", "_buf", "_i", "_n", "_blocks")

    def __init__(self, generator: np.random.Generator):
        self._gen = generator
        self._buf: list[float] = []
        self._i = 0  # next index into _buf
        self._n = 0  # len(_buf)
        self._blocks = 0  # blocks drawn from the generator

    @property
    def drawn(self) -> int:
        """How many uniforms have been consumed so far."""
        return (self._blocks - 1) * BLOCK + self._i if self._blocks else 0

    def _refill(self) -> list[float]:
        self._buf = buf = self._gen.random(BLOCK).tolist()
        self._n, self._blocks = BLOCK, self._blocks + 1
        return buf

    def __call__(self) -> float:
        i = self._i
        if i == self._n:
            self._refill()
            i = 0
        self._i = i + 1
        return self._buf[i]

    def take(self, n: int) -> list[float]:
        """The next ``n`` uniforms at once: the same values, in the same order, as ``n`` calls."""
        i = self._i
        j = i + n
        if j <= self._n:
            self._i = j
            return self._buf[i:j]
        out = self._buf[i:]
        while len(out) < n:
            buf = self._refill()
            k = n - len(out)
            out += buf[:k]
            self._i = min(k, BLOCK)
        return out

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


def episode_seed(seed: int, episode: int) -> np.random.SeedSequence:
    """``episode_seeds(seed, N)[episode]`` for any N > episode, without spawning the others."""
    return np.random.SeedSequence(seed, spawn_key=(episode,))


def uniforms_for(seed) -> Uniforms:
    if not isinstance(seed, np.random.SeedSequence):
        seed = np.random.SeedSequence(seed)
    return Uniforms(np.random.Generator(np.random.PCG64(seed)))
