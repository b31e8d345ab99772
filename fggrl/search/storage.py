"""Where a search keeps its study: checked before any trial runs, so nothing of an existing study is lost.

A study lives in an optuna RDB storage (SQLite by default), named after the search. It is refused,
with one line (exit 2), before anything is written, when the storage

- is in memory (``sqlite:///:memory:``): the study would vanish with the process;
- is a SQLite file of another program (it has tables, but not optuna's);
- holds a study of that name that fggrl search did not make, or made for another space or another
  grading of the values (``fggrl.specs.grades``), or that optimizes other directions (a
  single-objective or a "maximize" study);
- holds another fggrl search (two specs in one storage would share its CSV of trials);

or when its CSV of trials is a folder, or a file with other columns. Each storage has a CSV of its own,
named after it (``study.db`` -> ``study.db.trials.csv`` beside it), so two storages in one folder never
write each other's trials. One ``fggrl search`` at a
time works on a SQLite study (a lock file beside it): a second is refused rather than failing the
first one's running trials as stale.
"""

from __future__ import annotations

import csv
import fcntl
import os
import sqlite3
import warnings
from pathlib import Path

import optuna

from fggrl.errors import UsageError
from fggrl.specs.paths import LOGS_DIR

FINGERPRINT = "fggrl_fingerprint"
GRADING = "fggrl_grading"
DIRECTIONS = [optuna.study.StudyDirection.MINIMIZE, optuna.study.StudyDirection.MINIMIZE]  # deviance, departures
OPTUNA_TABLES = {"studies", "version_info"}

optuna.logging.set_verbosity(optuna.logging.ERROR)


def default_storage(name: str) -> str:
    return f"sqlite:///{LOGS_DIR / 'searches' / name / 'study.db'}"


def sqlite_file(url: str) -> Path | None:
    """The file of a SQLite URL (None for another database)."""
    if not url.startswith("sqlite:"):
        return None
    return Path(url.removeprefix("sqlite:///").split("?", 1)[0]) if url.startswith("sqlite:///") else None


CSV_SUFFIX = ".trials.csv"


def csv_path(url: str, name: str) -> Path:
    """The storage's CSV of trials: beside a SQLite file, named after it (``study.db.trials.csv``); under
    logs/searches/NAME for any other storage, named after a digest of its URL (one CSV per storage)."""
    f = sqlite_file(url)
    if f is not None and str(f) not in ("", ":memory:"):
        return f.with_name(f.name + CSV_SUFFIX)
    import hashlib

    return LOGS_DIR / "searches" / name / f"storage-{hashlib.sha256(url.encode()).hexdigest()[:12]}{CSV_SUFFIX}"


def check_url(url: str) -> None:
    """Refuse an in-memory storage and a SQLite file that another program made."""
    f = sqlite_file(url)
    if url.startswith("sqlite:") and (f is None or str(f) in ("", ".", ":memory:") or "mode=memory" in url):
        raise UsageError(f"the storage {url} is in memory: the study would be lost when the search ends; "
                         "give a file, e.g. sqlite:///logs/searches/NAME/study.db")
    if f is None:
        return
    if f.is_dir():
        raise UsageError(f"the storage {url} is a folder, not a SQLite file")
    if not f.exists() or f.stat().st_size == 0:
        if not f.parent.is_dir():
            raise UsageError(f"cannot open the storage {url}: no folder {f.parent}")
        return
    with open(f, "rb") as fh:
        magic = fh.read(16)
    if magic != b"SQLite format 3\x00":
        raise UsageError(f"the storage {url} is not a SQLite file")
    try:
        with sqlite3.connect(f"file:{f}?mode=ro", uri=True) as con:
            tables = {t for (t,) in con.execute("select name from sqlite_master where type = 'table'")}
    except sqlite3.Error as exc:
        raise UsageError(f"cannot open the storage {url}: {exc}") from None
    if tables and not OPTUNA_TABLES <= tables:
        raise UsageError(f"the storage {url} is a SQLite file of another program (tables "
                         f"{', '.join(sorted(tables)[:4])}): give another --storage")


def open_storage(url: str):
    """An optuna RDB storage (no heartbeat thread: stale trials are found by ``fail_stale``)."""
    check_url(url)
    kwargs = {"connect_args": {"timeout": 60}} if url.startswith("sqlite") else {}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            storage = optuna.storages.RDBStorage(url, engine_kwargs=kwargs)
    except Exception as exc:  # noqa: BLE001 - sqlalchemy and optuna raise many kinds; all are the user's to fix
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise UsageError(f"cannot open the storage {url}: {reason}") from None
    if url.startswith("sqlite"):
        _fast_commits(storage.engine)
    return storage


def _fast_commits(engine) -> None:
    """SQLite in write-ahead-log mode, synchronised at checkpoints only: a commit no longer waits for the
    disk (each trial commits about 25 times), and the file stays consistent if the process is killed."""
    from sqlalchemy import event

    def pragmas(connection, _record):
        cur = connection.cursor()
        cur.execute("PRAGMA journal_mode=WAL")
        cur.execute("PRAGMA synchronous=NORMAL")
        cur.close()

    event.listen(engine, "connect", pragmas)
    engine.dispose()  # the connections made before the listener go: every new one has the pragmas


class Lock:
    """An exclusive lock on a SQLite study (a file beside it), held while the search runs."""

    def __init__(self, url: str):
        self.fh = None
        f = sqlite_file(url)
        if f is None:
            return
        self.fh = open(f"{f}.lock", "w")
        try:
            fcntl.flock(self.fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self.fh.close()
            raise UsageError(f"another fggrl search is running on {url}: wait for it, or give another "
                             "--storage") from None

    def release(self) -> None:
        if self.fh is not None:
            fcntl.flock(self.fh, fcntl.LOCK_UN)
            self.fh.close()
            self.fh = None


def check_study(storage, spec, url: str) -> None:
    """Refuse a study of the spec's name that this search cannot use, and a CSV of trials shared with another."""
    summaries = {s.study_name: s for s in optuna.get_all_study_summaries(storage, include_best_trial=False)}
    found = summaries.get(spec.name)
    if found is not None:
        study_id = storage.get_study_id_from_name(spec.name)
        attrs = storage.get_study_user_attrs(study_id)
        directions = storage.get_study_directions(study_id)
        if FINGERPRINT not in attrs:
            raise UsageError(f"study {spec.name!r} in {url} was not made by fggrl search: use another --storage")
        if list(directions) != DIRECTIONS:
            shown = ", ".join(d.name.lower() for d in directions)
            raise UsageError(f"study {spec.name!r} in {url} optimizes ({shown}), not fggrl search's (deviance, "
                             "departures), both minimized: it was made by another program or an older fggrl; "
                             "use another --storage")
        if attrs[FINGERPRINT] != spec.fingerprint():
            raise UsageError(f"study {spec.name!r} in {url} was made with another search space "
                             f"(fingerprint {attrs[FINGERPRINT]}, this spec {spec.fingerprint()}): "
                             "use another --storage")
        if attrs.get(GRADING) != spec.grading():
            raise UsageError(f"study {spec.name!r} in {url} was made with another grading of the readings "
                             f"(grading {attrs.get(GRADING)}, now {spec.grading()}): its departures would be "
                             "counted wrong; use another --storage")
    here = csv_path(url, spec.name)
    others = [n for n, s in summaries.items() if n != spec.name and FINGERPRINT in s.user_attrs
              and csv_path(url, n) == here]
    if others:
        raise UsageError(f"the storage {url} already holds the search {others[0]!r}, whose trials go to the "
                         f"same {here}: give this search its own --storage")
    check_csv(here, spec)


def columns(spec) -> list[str]:
    return ["trial", "state", "episodes", "deviance_per_1000", "departures", *spec.figures,
            "duplicate_of", *spec.space]


def check_csv(path: Path, spec) -> None:
    if path.is_dir():
        raise UsageError(f"{path} is a folder: the search writes its trials there; move it away")
    if path.exists():
        try:
            with open(path, newline="") as fh:
                header = next(csv.reader(fh), [])
        except (OSError, UnicodeDecodeError) as exc:
            raise UsageError(f"cannot read {path}: {exc}") from None
        if header and header != columns(spec):
            raise UsageError(f"{path} holds the trials of another search (other columns): give this search "
                             "its own --storage")


def write_csv(path: Path, spec, rows: list[list]) -> None:
    """The whole CSV of trials, rewritten from the study: a temporary file renamed into place."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(columns(spec))
        w.writerows(rows)
    os.replace(tmp, path)
