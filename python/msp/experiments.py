"""Experiments from Python: train a run, read run and experiment folders (docs/python.md).

    import msp
    msp.train({"env": "acrobot", "target_episodes": 2000, "seed": 1}, out="runs/a")
    df = msp.read_log("runs/a")             # the target episodes, a pandas DataFrame
    msp.read_summary("runs/a")["final_recent_reward"]

``msp.train`` is ``msp train --out``: the same configuration keys and checks,
the same run folder, byte for byte. The readers read with the C++ library's
own readers (plain and compressed logs alike), so what they return is what
``msp report`` sees. pandas (Debian's python3-pandas) is needed only by the
functions that return DataFrames, and imported when one is first called.
"""

from __future__ import annotations

import json
import os
import pathlib
from typing import Any, Iterable, Mapping

from msp import _msp

__all__ = [
    "train", "resume", "resolved_config", "read_log", "read_summary", "read_exploration", "read_config",
    "read_experiment", "write_report", "Experiment",
]

if not getattr(_msp, "has_experiments", False):  # Note [python experiments] (python/CMakeLists.txt)
    _MISSING = ("this msp module was built without the experiments library (configured with MSP_LIBRARIES_ONLY=ON): "
                "msp.train and the run readers are not available")
else:
    _MISSING = ""


def _check_built() -> None:
    if _MISSING:
        raise ImportError(_MISSING)


def _pandas():
    """pandas, imported on first use; an ImportError naming the Debian package if it is missing."""
    try:
        import pandas
    except ImportError as e:
        raise ImportError("this msp function returns a pandas DataFrame: install pandas "
                          "(Debian: apt install python3-pandas)") from e
    return pandas


def _config_args(config: Mapping[str, Any] | str | os.PathLike | None,
                 set: Iterable[str] | Mapping[str, Any] | None) -> tuple[dict | None, str, list[str]]:
    if isinstance(set, Mapping):
        raise TypeError("msp.train: set= takes 'key=value' strings as `msp train --set` does; put a dict of keys "
                        "in config")
    sets = [] if set is None else ([set] if isinstance(set, str) else list(set))
    for s in sets:
        if not isinstance(s, str):
            raise TypeError(f"msp.train: set= takes 'key=value' strings, not {type(s).__name__}")
    if config is None:
        return None, "", sets
    if isinstance(config, (str, os.PathLike)):
        path = os.fspath(config)
        if not os.path.isfile(path):
            raise _msp.ConfigError(f"msp.train: the configuration file {path} does not exist")
        return None, path, sets
    if isinstance(config, Mapping):
        return dict(config), "", sets
    raise TypeError(f"msp.train: config is a dict of msp's keys or the path of a TOML file, not "
                    f"{type(config).__name__}")


def train(config: Mapping[str, Any] | str | os.PathLike | None, out: str | os.PathLike, *,
          set: Iterable[str] | None = None, quiet: bool = False, wait_for_lock: bool = False) -> pathlib.Path:
    """Trains one run into the folder ``out``, exactly as ``msp train --out OUT`` does.

    ``config``: a dict of msp's configuration keys (``msp train --list-keys``),
    dotted (``{"network.features": 8}``) or nested (``{"network": {"features":
    8}}``), a ``preset`` key applied first; or the path of a TOML file (``msp
    train --config``); or None for every default. ``set``: ``"key=value"``
    overrides over it, as ``--set`` takes them. Every key and value is checked
    as ``msp train`` checks it: a ConfigError (a ValueError) with msp's message.

    A fresh folder starts the run; a folder holding the same run (its
    config.toml means the same configuration) continues it from its newest
    checkpoint, or returns at once if it has finished; a folder of another
    run raises RunFolderError. The files (config.toml, log, checkpoints,
    summary.json, exploration) are those of ``msp train``, byte for byte for
    the same configuration.

    Progress goes to stderr as ``msp train`` prints it, none with
    ``quiet=True``. The GIL is released while training. Ctrl-C (SIGINT, or any
    signal whose Python handler raises) stops the run at its next batch
    boundary with a checkpoint written and raises KeyboardInterrupt (or what
    the handler raised): ``msp.train`` with the same arguments, or
    ``msp.resume(out)``, then continues it byte-identically.

    Returns the run folder as a pathlib.Path. Errors: ConfigError,
    RunFolderError (another run's folder; DamagedRunError for one whose files
    disagree with its checkpoint; one that another process is training, unless
    ``wait_for_lock``), OutputError (an OSError: the folder cannot be
    written), NonFiniteError (an ArithmeticError: a non-finite loss stopped
    training).
    """
    _check_built()
    cfg, path, sets = _config_args(config, set)
    out = pathlib.Path(out)
    _msp.train(cfg, path, sets, os.fspath(out), False, bool(quiet), bool(wait_for_lock))
    return out


def resume(run_dir: str | os.PathLike, *, quiet: bool = False, wait_for_lock: bool = False) -> pathlib.Path:
    """Continues the run in ``run_dir`` with the configuration stored there (``msp train --resume``).

    RunFolderError if ``run_dir`` has no config.toml. Otherwise as ``train``.
    """
    _check_built()
    run_dir = pathlib.Path(run_dir)
    _msp.train(None, "", [], os.fspath(run_dir), True, bool(quiet), bool(wait_for_lock))
    return run_dir


def resolved_config(config: Mapping[str, Any] | str | os.PathLike | None = None, *,
                    set: Iterable[str] | None = None) -> str:
    """The configuration ``train`` would run, as TOML with each value's origin (``msp train --print-config``)."""
    _check_built()
    return _msp.resolved_config(*_config_args(config, set))


def _run_dir(run_dir: str | os.PathLike) -> pathlib.Path:
    d = pathlib.Path(run_dir)
    if not d.is_dir():
        raise _msp.RunFolderError(f"{d} is not a run folder (no such folder)")
    return d


def read_config(run_dir: str | os.PathLike) -> str:
    """The resolved configuration stored in a run folder's config.toml, as msp reads it (TOML text)."""
    _check_built()
    d = _run_dir(run_dir)
    if not (d / "config.toml").exists():
        raise _msp.RunFolderError(f"{d} is not a run folder (no config.toml)")
    return _msp.run_config_toml(os.fspath(d))


def read_log(run_dir: str | os.PathLike, kind: str | None = "target"):
    """The log lines of one ``kind`` of a run folder as a pandas DataFrame (``kind=None``: every line).

    The log is log.jsonl.zst or log.jsonl, read by msp's C++ reader: one row a
    line, one column a key (in the order keys first appear; None where a line
    lacks one). Kinds: "target" (one row a target episode: episode, reward,
    steps, env_steps, ...), "selfplay", "update" (docs/selfplay.md, "The
    log"). In a run that has not finished, a torn last line (the run writing
    it, or a crash) is skipped, as ``msp report`` skips it; in a finished run
    it is a LogError, as is any line that is not a JSON object with a string
    "kind". ``df.attrs`` holds "path" and "partial_tail" (whether a torn line
    was skipped).
    """
    _check_built()
    pd = _pandas()
    d = _run_dir(run_dir)
    path = _msp.run_log_path(os.fspath(d))
    if not os.path.exists(path):
        raise _msp.RunFolderError(f"{d} has no log (log.jsonl.zst or log.jsonl): not a run folder, or not started")
    cols = _msp.read_log_columns(path, not _msp.run_finished(os.fspath(d)), kind)
    df = pd.DataFrame(dict(zip(cols["columns"], cols["data"])), columns=cols["columns"])
    df.attrs["path"] = path
    df.attrs["partial_tail"] = cols["partial_tail"]
    return df


def read_summary(run_dir: str | os.PathLike) -> dict[str, Any]:
    """A finished run's summary.json as a dict; RunFolderError if the run has not finished."""
    _check_built()
    d = _run_dir(run_dir)
    p = d / "summary.json"
    if not p.exists():
        raise _msp.RunFolderError(f"{d} has no summary.json: the run has not finished "
                                  f"(msp.resume({str(d)!r}) continues it)")
    try:
        return json.loads(p.read_text())
    except ValueError as e:
        raise _msp.LogError(f"{p}: not valid JSON ({e})") from None


def read_exploration(run_dir: str | os.PathLike):
    """Alice's (s0, sT) pairs of a finished run (exploration.jsonl[.zst]) as a pandas DataFrame.

    Columns: episode, start, end; each start/end cell a numpy array: the
    float64 observation (classic control) or the int32 indices of its ones
    (MazeBase; ``df.attrs["sparse"]`` is True). ``numpy.stack(df.start)``
    gives the dense starts as one matrix. Read by msp's C++ reader, which
    checks every line (LogError with file:line). Empty for a run without
    self-play; RunFolderError if the run has not written the file yet.
    """
    _check_built()
    pd = _pandas()
    d = _run_dir(run_dir)
    path = _msp.run_exploration_path(os.fspath(d))
    ex = _msp.read_exploration_pairs(path)
    if not ex["exists"]:
        raise _msp.RunFolderError(f"{d} has no exploration.jsonl[.zst]: written when a run finishes")
    df = pd.DataFrame({"episode": ex["episode"], "start": ex["start"], "end": ex["end"]},
                      columns=["episode", "start", "end"])
    df.attrs["path"] = path
    df.attrs["sparse"] = ex["sparse"]
    return df


class Experiment:
    """An experiment folder of ``msp experiment``, as ``msp experiment status`` and ``msp report`` see it.

    ``name``, ``backend`` ("local" or "slurm"), ``dir``, ``report`` (the
    experiment file's [report] table), ``runs`` (a pandas DataFrame, one row a
    run in plan order: run, label, seed, setting, dir, state, episodes,
    total_episodes, exit_code, detail, bytes; state is "done", "running",
    "queued", "failed", "unstarted" or "damaged") and ``rewards()``.
    """

    def __init__(self, dir: pathlib.Path, status: dict[str, Any]):
        self.dir = dir
        self.name: str = status["name"]
        self.backend: str = status["backend"]
        self.report: dict[str, Any] = status["report"]
        self.status_code: int = status["code"]
        self._runs: list[dict[str, Any]] = status["runs"]

    @property
    def runs(self):
        pd = _pandas()
        cols = ["run", "label", "seed", "setting", "dir", "state", "episodes", "total_episodes", "exit_code",
                "detail", "bytes"]
        return pd.DataFrame(self._runs, columns=cols)

    def rewards(self, label: str | None = None):
        """Every run's target rewards as one long pandas DataFrame (of one ``label``, or all).

        Columns: run, label, seed, episode (1-based), reward, env_steps; read as
        ``msp report`` reads them (a torn last line of an unfinished run
        skipped). ``df.pivot(index="episode", columns="seed", values="reward")``
        gives one column a seed.
        """
        pd = _pandas()
        import numpy as np
        labels = {r["label"] for r in self._runs}
        if label is not None and label not in labels:
            raise _msp.InputError(f"experiment {self.name}: no label {label!r} (labels: {', '.join(sorted(labels))})")
        frames = []
        for r in self._runs:
            if label is not None and r["label"] != label:
                continue
            rw = _msp.read_rewards(_msp.run_log_path(r["dir"]), not _msp.run_finished(r["dir"]))
            n = len(rw["reward"])
            frames.append(pd.DataFrame({
                "run": [r["run"]] * n, "label": [r["label"]] * n, "seed": np.full(n, r["seed"], dtype=np.uint64),
                "episode": np.arange(1, n + 1, dtype=np.int64), "reward": rw["reward"],
                "env_steps": rw["env_steps"],
            }))
        if not frames:
            return pd.DataFrame(columns=["run", "label", "seed", "episode", "reward", "env_steps"])
        return pd.concat(frames, ignore_index=True)

    def __repr__(self) -> str:
        states: dict[str, int] = {}
        for r in self._runs:
            states[r["state"]] = states.get(r["state"], 0) + 1
        return (f"<msp.Experiment {self.name!r} ({self.backend}): {len(self._runs)} runs: "
                + ", ".join(f"{n} {s}" for s, n in states.items()) + ">")


def read_experiment(dir: str | os.PathLike) -> Experiment:
    """The experiment in folder ``dir`` (written by ``msp experiment``): its runs, their states, their rewards."""
    _check_built()
    d = pathlib.Path(dir)
    return Experiment(d, _msp.experiment_status(os.fspath(d)))


def write_report(dir: str | os.PathLike, *, figures: bool = True, finished_only: bool = False,
                 per_seed: bool = False, resamples: int = 10000, seed: int = 20180611,
                 gnuplot: str = "gnuplot") -> dict[str, Any]:
    """Writes ``dir``/report.md and its figures, as ``msp report`` does; returns what was written.

    ``figures=False`` writes the figures' data and gnuplot scripts without
    running gnuplot. Errors: ReportError (ReportInputError, PlotError of msp),
    ConfigError (not an experiment folder).
    """
    _check_built()
    if not 100 <= int(resamples) <= 10_000_000:  # `msp report --resamples`'s range
        raise ValueError(f"msp.write_report: resamples is {resamples}; it must be in 100..10000000")
    return _msp.write_report(os.fspath(dir), bool(figures), bool(finished_only), bool(per_seed), int(resamples),
                             int(seed), str(gnuplot))
