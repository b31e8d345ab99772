"""An independent rebuild of the utility table from a log's recorded updates (paper 4.1, docs/design.md section 4).

It does not use fggrl.learning: it applies each recorded update to its own table and checks that
the update is the one the paper's rules call for at that moment.
"""

from __future__ import annotations

from dataclasses import dataclass, field

TOL = 1e-9
# The fields each kind of update needs (the schema lets them be null, as other kinds leave them).
NEEDS = {"evaporate": ("factor",), "initialise": ("from", "to", "after"),
         "reward": ("from", "to", "before", "after", "reward", "weight"), "remove-transition": ("from", "to"),
         "remove-state": ("from",), "clear-history": ()}


@dataclass
class UtilityAudit:
    learning: object  # fggrl.specs.learning.Learning: the constants and readings the run used
    initial_state: tuple
    table: dict = field(default_factory=dict)  # (P, Q) -> utility, P and Q as tuples
    history: list = field(default_factory=list)  # transitions taken, oldest first

    def _r(self, name):
        return getattr(self.learning.readings, name)

    def weights(self, n: int) -> list[float]:
        """Eq. (3) weights of the last n transitions, oldest first (the newest last)."""
        g, size = self.learning.learning_rate, self.learning.history
        mode = self._r("eq3_weight")
        return [1.0 if mode == "one" else g ** ((size - 1 - k) if mode == "gamma^(n-i)" else -(size - 1 - k))
                for k in range(size - n, size)]

    def expected(self, u: float, reward: float, w: float) -> float:
        mode = self._r("negative_reward_scale")
        if reward >= 0 or mode == "1-u":
            new = u + w * reward * (1 - u)
        elif mode == "u":
            new = u + w * reward * u
        else:
            new = u + w * reward
        return min(max(new, self.learning.min_utility), self.learning.max_utility)

    def state_sum(self, p) -> float:
        return sum(u for (a, _), u in self.table.items() if a == p)

    def memorized_states(self, five: bool = False) -> set:
        if self.learning.readings.memorized_states(five) == "transition-targets":
            s = {q for (_, q) in self.table}
        else:
            s = {p for (p, _) in self.table}
        return s | {self.initial_state}

    def step(self, rec: dict, events: list[dict]) -> list[str]:
        """Apply one step's recorded updates; return what breaks the rules (empty if nothing)."""
        L, bad = self.learning, []
        state, nxt = tuple(rec["state"]), tuple(rec["next"])
        reset = rec["source"] == "reset"
        taken = None if reset else (state, nxt)
        hist = (self.history + [taken])[-L.history:] if taken else list(self.history)
        rewards_expected, rewards_seen, evaporations = None, [], 0
        # reading fall_distributes_reward: each fall of the step first shares the give-up reward over the
        # history as it stood (section 5, Eq. (5)), before the step's own update
        falls_left = rec["falls"] if self._r("fall_distributes_reward") else 0
        initialised = None  # the transition Eq. (2) set to 0.5 this step
        fall_share: list = []  # what the current fall's sharing has yet to update, (index, transition)
        for ev in events:
            kind = ev["kind"]
            missing = [f for f in NEEDS[kind] if ev[f] is None]
            if missing:
                bad.append(f"a {kind} update with no {' and no '.join(missing)}")
                continue
            key = (tuple(ev["from"]), tuple(ev["to"])) if ev.get("from") and ev.get("to") else None
            if kind == "reward" and rewards_expected is None and falls_left and not fall_share:
                fall_share = [(i, t) for i, t in enumerate(self.history) if t in self.table]
                if not fall_share:  # nothing of the history memorized: no fall shares anything any more
                    falls_left = 0
            if kind == "reward" and fall_share:
                i, want = fall_share.pop(0)
                if not fall_share:
                    falls_left -= 1
                if key != want:
                    bad.append(f"a fall shared its reward with {key}, the history calls for {want}")
                    continue
                u, w = self.table[key], self.weights(len(self.history))[i]
                if abs(ev["reward"] - L.give_up_reward) > TOL or abs(ev["weight"] - w) > TOL:
                    bad.append(f"a fall's share to {key}: reward {ev['reward']}, weight {ev['weight']:.6g}; "
                               f"Eq. (5) and Eq. (3) give {L.give_up_reward}, {w:.6g}")
                elif abs(ev["after"] - self.expected(u, L.give_up_reward, w)) > TOL:
                    bad.append(f"a fall's share to {key}: recorded {ev['after']:.6g}, Eq. (3) gives "
                               f"{self.expected(u, L.give_up_reward, w):.6g}")
                self.table[key] = ev["after"]
                continue
            if kind == "evaporate":
                evaporations += 1
                if abs(ev["factor"] - L.evaporation) > TOL:
                    bad.append(f"evaporation factor {ev['factor']} is not the spec's {L.evaporation}")
                keep = set()
                if self._r("evaporation") == "all-but-taken" and taken:
                    keep = {taken}
                elif self._r("evaporation") == "all-but-rewarded":
                    keep = set(hist)
                for k in self.table:
                    if k not in keep:
                        self.table[k] *= ev["factor"]
            elif kind == "initialise":
                if key != taken:
                    bad.append(f"initialised {key} but the step took {taken}")
                if key in self.table:
                    bad.append(f"initialised {key}, which was already memorized")
                if abs(ev["after"] - L.initial) > TOL:
                    bad.append(f"initial utility {ev['after']} is not Eq. (2)'s {L.initial}")
                self.table[key] = ev["after"]
                initialised = key
            elif kind == "reward":
                if rewards_expected is None:
                    rewards_expected = [(i, t) for i, t in enumerate(hist) if t in self.table]
                rewards_seen.append(key)
                if key not in self.table:
                    bad.append(f"rewarded {key}, which is not memorized")
                    continue
                k = len(rewards_seen) - 1
                u = self.table[key]
                if abs(ev["before"] - u) > TOL:
                    bad.append(f"reward update of {key}: recorded before={ev['before']:.6g}, table has {u:.6g}")
                if abs(ev["reward"] - rec["reward"]) > TOL:
                    bad.append(f"distributed reward {ev['reward']} is not the step's {rec['reward']}")
                if k < len(rewards_expected) and rewards_expected[k][1] == key:
                    w = self.weights(len(hist))[rewards_expected[k][0]]
                    if abs(ev["weight"] - w) > TOL:
                        bad.append(f"Eq. (3) weight {ev['weight']:.6g} of {key} should be {w:.6g}")
                    want = self.expected(u, rec["reward"], w)
                    if abs(ev["after"] - want) > TOL:
                        bad.append(f"Eq. (3) gives {want:.6g} for {key}, recorded {ev['after']:.6g}")
                self.table[key] = ev["after"]
            elif kind == "remove-transition":
                if key not in self.table:
                    bad.append(f"removed {key}, which is not memorized")
                    continue
                u = self.table.pop(key)
                if ev.get("reason") == "below-min-transition" and u >= L.min_transition - TOL:
                    bad.append(f"removed {key} at utility {u:.6g}, not below {L.min_transition}")
            elif kind == "remove-state":
                p = tuple(ev["from"])
                total = self.state_sum(p)
                if total >= L.min_state_sum - TOL:
                    bad.append(f"removed state {p} with utility sum {total:.6g}, not below {L.min_state_sum}")
                for k in [k for k in self.table if k[0] == p]:
                    del self.table[k]
            elif kind == "clear-history":
                if not reset:
                    bad.append("history cleared at a step that is not a reset")
        if rewards_expected is None:  # no share recorded: what was memorized when the reward was distributed
            late = initialised if self._r("new_transition_init") == "after-reward" else None
            rewards_expected = [(i, t) for i, t in enumerate(hist) if t in self.table and t != late]
        rewards_expected = [t for _, t in rewards_expected]
        if rewards_seen != rewards_expected:
            bad.append(f"Eq. (3) updated {len(rewards_seen)} transitions; the last {L.history} transitions "
                       f"call for {len(rewards_expected)} ({_first_difference(rewards_seen, rewards_expected)})")
        if evaporations != (0 if self._r("evaporation") == "none" else 1):
            bad.append(f"{evaporations} evaporations in one iteration")
        for k, u in self.table.items():
            if u < L.min_transition - TOL:
                bad.append(f"transition {k} left at utility {u:.6g}, below {L.min_transition}")
        for p in {a for a, _ in self.table}:
            if p != self.initial_state and self.state_sum(p) < L.min_state_sum - TOL:
                bad.append(f"state {p} left with utility sum below {L.min_state_sum}")
        if rec["memorized_transitions"] != len(self.table):
            bad.append(f"memorized_transitions {rec['memorized_transitions']}, the rebuilt table has {len(self.table)}")
        five = rec["legs"] == "five"
        if rec["memorized_states"] != len(self.memorized_states(five)):
            bad.append(f"memorized_states {rec['memorized_states']}, the rebuilt table has "
                       f"{len(self.memorized_states(five))}")
        self.history = hist
        if reset and self._r("history_at_reset") == "clear":
            self.history = []
        return bad


def _first_difference(seen, expected) -> str:
    for i, (a, b) in enumerate(zip(seen, expected)):
        if a != b:
            return f"first difference at share {i + 1}: {a} recorded, {b} expected"
    return "a share is missing" if len(seen) < len(expected) else "an extra share"
