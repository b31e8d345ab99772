"""The study: batches of proposed trials, screened in rungs together, told back in trial order.

The study holds two objectives, both minimized: a trial's deviance per 1000 episodes
(``fggrl.search.objective``) and its number of departures from the text (``fggrl.specs.grades``);
the search looks for the front of fit against departures, not only for the best fit. The points
are proposed by ``fggrl.search.propose`` (random points level by level, then neighbours of each
level's best: a constrained search for each level), enqueued, and run in batches of
``[sampler] batch``. A batch's points depend only on the trials complete before it and the seed;
its episodes run together on the search's workers (``fggrl.search.pool``) and the results are told
back in trial order. Nothing depends on which worker finishes first, so the same spec, seed and
``--trials N`` give the same trials for any ``--jobs``.

Rungs: rung k adds the episodes up to ``rungs[k]`` with run seed ``screening_seed + k``, so every
trial meets the same episodes. Between rungs a trial goes on only if its deviance is among the best
``keep`` of the trials *with as many departures* that reached the rung (itself and the earlier trials
of its batch included): a trial competes with its own level of the front. A trial stopped at a rung
is told with its deviance there (per 1000 episodes, so comparable); only trials that ran every rung
are candidates for confirmation. A trial that draws a combination already run repeats its figures
without running an episode.

``--trials N`` is the number of complete trials the study holds, exactly. Trials left RUNNING by a
killed search are failed when the study is opened again, and the trials of an interrupted batch are
run again, with the same values, first.
"""

from __future__ import annotations

import time

import optuna
from optuna.distributions import CategoricalDistribution
from optuna.trial import TrialState

from fggrl.errors import UsageError
from fggrl.search import storage as st
from fggrl.search.objective import per_1000, summed_deviance
from fggrl.search.propose import point_key, propose
from fggrl.search.spec import SearchSpec
from fggrl.search.study import counts
from fggrl.signals import critical

ATTRS = "fggrl"  # one user attribute per trial (one storage write): episodes, counts, rungs, departures
WALL = "fggrl_wall_seconds"


def make_study(spec: SearchSpec, storage, url: str):
    """The study named after the search, created or loaded, after every check of ``storage.check_study``."""
    st.check_study(storage, spec, url)
    study = optuna.create_study(storage=storage, study_name=spec.name, directions=["minimize", "minimize"],
                                sampler=optuna.samplers.RandomSampler(seed=spec.sampler_seed),  # never asked:
                                load_if_exists=True)  # every trial is enqueued by fggrl.search.propose
    if st.FINGERPRINT not in study.user_attrs:
        study.set_user_attr(st.GRADING, spec.grading())
        study.set_user_attr("fggrl_search", spec.describe())
        if len(spec.literal) == len(spec.space):  # the literal reading is in the space: trial 0 measures it
            study.enqueue_trial(dict(spec.literal), user_attrs={"literal": True})
        study.set_user_attr(st.FINGERPRINT, spec.fingerprint())  # last: a study half made is not fggrl's
    return study


def info(t) -> dict:
    return t.user_attrs.get(ATTRS, {})


def complete(study) -> list:
    return study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))


def fully_screened(spec: SearchSpec, study) -> list:
    """Complete trials that ran every rung (not repeats): the candidates for confirmation."""
    return [t for t in complete(study) if info(t).get("episodes") == spec.rungs[-1] and "duplicate_of" not in info(t)]


def fail_stale(study) -> int:
    """Fail the trials a killed search left RUNNING (the lock says no other search runs on this study)."""
    stale = study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))
    for t in stale:
        study._storage.set_trial_state_values(t._trial_id, TrialState.FAIL)
    return len(stale)


def requeue_interrupted(study) -> int:
    """The failed trials after the last complete one (an interrupted batch) are enqueued again, in order."""
    trials = study.get_trials(deepcopy=False)
    last = max((t.number for t in trials if t.state is TrialState.COMPLETE), default=-1)
    waiting = [point_key(t.params) for t in trials if t.state is TrialState.WAITING]
    again = [t for t in trials if t.state is TrialState.FAIL and t.number > last and t.params]
    n = 0
    for t in again:
        if point_key(t.params) in waiting:
            waiting.remove(point_key(t.params))
            continue
        study.enqueue_trial(dict(t.params), user_attrs={k: v for k, v in t.user_attrs.items() if k == "literal"},
                            skip_if_exists=False)
        n += 1
    return n


def _csv_rows(spec: SearchSpec, study) -> list[list]:
    rows = []
    for t in complete(study):
        a = info(t)
        state = "COMPLETE" if a.get("reached") == spec.rungs[-1] else "PRUNED"
        rows.append([t.number, state, a.get("episodes", 0), round(t.values[0], 3), len(a.get("departures", [])),
                     *(a.get("counts", {}).get(k, "") for k in spec.figures), a.get("duplicate_of", ""),
                     *(t.params.get(k, "") for k in spec.space)])
    return rows


class Screening:
    """One batch: the rungs of its trials, run together, and the verdicts at each rung."""

    def __init__(self, spec: SearchSpec, pool, study):
        self.spec, self.pool, self.study = spec, pool, study

    def reached(self, rung: int, level: int) -> list[float]:
        """Deviances at ``rung`` of the earlier trials with ``level`` departures (repeats left out)."""
        out = []
        for t in complete(self.study):
            a = info(t)
            if "duplicate_of" not in a and len(a.get("departures", [])) == level and str(rung) in a.get("rungs", {}):
                out.append(a["rungs"][str(rung)])
        return out

    def run(self, values: list[dict]) -> list[dict]:
        spec = self.spec
        n = len(values)
        levels = [len(spec.departures(v)) for v in values]
        earlier = {point_key(t.params): t for t in complete(self.study) if "duplicate_of" not in info(t)}
        first: dict[tuple, int] = {}
        results: list[dict | None] = [None] * n
        alive = []
        for i, v in enumerate(values):
            k = point_key(v)
            if k in earlier:
                t = earlier[k]
                results[i] = {**info(t), "episodes": 0, "duplicate_of": t.number, "value": t.values[0]}
            elif k in first:
                results[i] = {"twin": first[k]}
            else:
                first[k] = i
                alive.append(i)
        totals = {i: dict.fromkeys(spec.figures, 0) for i in alive}
        rungs = {i: {} for i in alive}
        reached = {}
        done = 0
        for r, (rung, seed) in enumerate(zip(spec.rungs, spec.screening_seeds())):
            tallies = self.pool.tallies([spec.base.setup(values[i]) for i in alive], rung - done, seed)
            for i, tally in zip(alive, tallies):
                c, _ = counts(tally)
                totals[i] = {k: totals[i].get(k, 0) + c[k] for k in c}
                rungs[i][str(rung)] = per_1000(summed_deviance(totals[i], rung, spec.figures), rung)
                reached[i] = rung
            done = rung
            if r == len(spec.rungs) - 1:
                break
            survivors, seen = [], {}
            for i in alive:  # in trial order: each verdict sees the earlier trials of the batch
                level = levels[i]
                seen.setdefault(level, self.reached(rung, level))
                seen[level].append(rungs[i][str(rung)])
                ranked = sorted(seen[level])
                if rungs[i][str(rung)] <= ranked[max(1, int(len(ranked) * spec.keep)) - 1]:
                    survivors.append(i)
            alive = survivors
        for i in first.values():
            results[i] = {"episodes": reached[i], "reached": reached[i], "counts": totals[i], "rungs": rungs[i],
                          "value": rungs[i][str(reached[i])]}
        for i, res in enumerate(results):
            if "twin" in res:
                src = results[res["twin"]]
                results[i] = {**src, "episodes": 0, "duplicate_of": None, "twin_index": res["twin"]}
            results[i]["departures"] = spec.departures(values[i])
        return results


def run_search(spec: SearchSpec, study, pool, trials: int, url: str, progress=None) -> dict:
    """Batches until the study holds ``trials`` complete trials; returns what this run did."""
    if trials < 0:
        raise UsageError(f"--trials must be at least 0, got {trials}")
    t0 = time.time()
    stale = fail_stale(study)
    requeue_interrupted(study)
    dists = {k: CategoricalDistribution(v) for k, v in spec.space.items()}
    csv = st.csv_path(url, spec.name)
    ran, episodes = 0, 0
    screening = Screening(spec, pool, study)
    try:
        while (held := len(complete(study))) < trials:
            every = study.get_trials(deepcopy=False)
            done = [(dict(t.params), t.values[0], info(t).get("reached") == spec.rungs[-1])
                    for t in every if t.state is TrialState.COMPLETE and "duplicate_of" not in info(t)]
            taken = {point_key(t.params) for t in every if t.params}
            waiting = sum(t.state is TrialState.WAITING for t in every)
            for index in range(held + waiting, held + min(spec.batch, trials - held)):
                with critical():
                    study.enqueue_trial(propose(spec, index, done, taken), skip_if_exists=False)
            asked = []
            try:
                for _ in range(min(spec.batch, trials - held)):
                    with critical():  # a stop signal waits until the storage write is done
                        asked.append(study.ask(fixed_distributions=dists))
                results = screening.run([dict(t.params) for t in asked])
                for t, res in zip(asked, results):  # told back in trial order
                    if res.get("twin_index") is not None:
                        res["duplicate_of"] = asked[res.pop("twin_index")].number
                    value = res.pop("value")
                    res.pop("twin", None)
                    with critical():
                        study._storage.set_trial_user_attr(t._trial_id, ATTRS, res)
                        study.tell(t, values=[value, len(res["departures"])])
                    episodes += res["episodes"]
            except BaseException:
                fail_stale(study)  # the storage stays consistent: no trial left RUNNING (the lock: all are ours)
                raise
            ran += len(asked)
            with critical():
                st.write_csv(csv, spec, _csv_rows(spec, study))
            if progress is not None:
                progress(study, ran, trials, time.time() - t0)
    finally:
        seconds = time.time() - t0
        with critical():
            study.set_user_attr(WALL, study.user_attrs.get(WALL, 0.0) + seconds)
    return {"ran": ran, "episodes": episodes, "seconds": seconds, "stale": stale}


__all__ = ["make_study", "run_search", "complete", "fully_screened", "info", "fail_stale"]
