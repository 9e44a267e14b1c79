"""Experiments from Python (docs/python.md, "Experiments from Python"): msp.train and the readers.

msp.train must be `msp train --out`: the same run folder, byte for byte, so
these tests train the same configurations with the build's msp (MSP_BINARY)
and through the module and compare the files. The readers are held against
the text of the logs (a plain-format run of the same seed), against what the
command line reports, and against torn and malformed logs.
"""

import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import textwrap
import threading
import time

import pytest

import msp

pd = pytest.importorskip("pandas", reason="python3-pandas (bash scripts/install-deps.sh)")

MSP = os.environ.get("MSP_BINARY", "")
needs_cli = pytest.mark.skipif(not MSP or not os.path.exists(MSP), reason="MSP_BINARY names no built msp")
pytestmark = pytest.mark.skipif(not msp._msp.has_experiments, reason="the module was built without experiments/")

# Small: a few seconds of training, several checkpoints (every two Bob
# updates) and frames, self-play lines and Alice's exploration pairs.
SMALL = {
    "env": "mazebase-lightkey",
    "setting": "selfplay",
    "target_episodes": 320,
    "batch_size": 16,
    "checkpoint_every": 2,
    "network.features": 8,
    "seed": 5,
}

# Long enough that a stop requested at its first checkpoint comes well
# before its end (hundreds of batches).
LONG = dict(SMALL, target_episodes=6000, checkpoint_every=4, seed=7)


def as_set_args(config):
    args = []
    for k, v in config.items():
        args += ["--set", f"{k}={str(v).lower() if isinstance(v, bool) else v}"]
    return args


def cli_train(out, config, *extra):
    return subprocess.run([MSP, "train", "-q", "--out", str(out), *as_set_args(config), *extra], check=True,
                          capture_output=True, text=True)


def run_files(d):
    """Every file of a run folder that must be byte-identical: all but timing.jsonl, config.toml and the lock."""
    d = pathlib.Path(d)
    out = {}
    for p in sorted(d.rglob("*")):
        rel = p.relative_to(d).as_posix()
        if p.is_file() and rel not in ("timing.jsonl", "config.toml", ".lock"):
            out[rel] = p.read_bytes()
    return out


def assert_same_run(a, b):
    fa, fb = run_files(a), run_files(b)
    assert sorted(fa) == sorted(fb)
    assert any(k.startswith("checkpoints/") for k in fa)
    assert "summary.json" in fa and "log.jsonl.zst" in fa
    for k in fa:
        assert fa[k] == fb[k], f"{k} differs between {a} and {b}"


@pytest.fixture(scope="module")
def cli_runs(tmp_path_factory):
    """The small configuration trained by the command line, compressed and plain."""
    if not MSP or not os.path.exists(MSP):
        pytest.skip("MSP_BINARY names no built msp")
    root = tmp_path_factory.mktemp("cli")
    cli_train(root / "zst", SMALL)
    cli_train(root / "plain", SMALL, "--set", "log.format=jsonl")
    return root / "zst", root / "plain"


@pytest.fixture(scope="module")
def py_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("py") / "run"
    assert msp.train(SMALL, out=out, quiet=True) == out
    return out


# ---- msp.train = msp train ----


@needs_cli
def test_train_writes_the_files_of_msp_train(cli_runs, py_run):
    assert_same_run(cli_runs[0], py_run)
    # config.toml differs in the origins its comments name, not in a value
    strip = [line.split("#")[0].rstrip() for line in (py_run / "config.toml").read_text().splitlines()]
    assert strip == [line.split("#")[0].rstrip() for line in (cli_runs[0] / "config.toml").read_text().splitlines()]
    assert "# msp.train config" in (py_run / "config.toml").read_text()


@needs_cli
def test_train_on_a_finished_cli_run_is_the_same_run(cli_runs, tmp_path, capfd):
    d = tmp_path / "copy"
    shutil.copytree(cli_runs[0], d)
    before = run_files(d)
    msp.train(SMALL, out=d)  # the same run: nothing to do
    assert "already finished" in capfd.readouterr().err
    assert run_files(d) == before


@needs_cli
def test_toml_file_and_set_are_msp_trains(cli_runs, tmp_path):
    cfg = tmp_path / "small.toml"
    base = {k: v for k, v in SMALL.items() if k not in ("seed", "network.features")}
    cfg.write_text("".join(f"{k} = {json.dumps(v)}\n" for k, v in base.items()) + "[network]\nfeatures = 8\n")
    out = tmp_path / "run"
    msp.train(cfg, out=out, set=["seed=5"], quiet=True)
    assert_same_run(cli_runs[0], out)
    cli = tmp_path / "cli"
    subprocess.run([MSP, "train", "-q", "--config", str(cfg), "--set", "seed=5", "--out", str(cli)], check=True)
    a, b = (cli / "config.toml").read_text(), (out / "config.toml").read_text()
    assert f"# file {cfg}" in a and a == b.replace("# msp.train set", "# --set")


def test_nested_and_dotted_dicts_and_presets_resolve_alike():
    dotted = msp.resolved_config({"env": "acrobot", "network.features": 12, "loss.gamma": 0.5})
    nested = msp.resolved_config({"env": "acrobot", "network": {"features": 12}, "loss": {"gamma": 0.5}})
    assert dotted == nested
    assert "features = 12" in dotted
    with_set = msp.resolved_config({"env": "acrobot"}, set=["network.features=12", "loss.gamma=0.5"])
    assert with_set.replace("msp.train set", "msp.train config") == dotted
    # a preset is applied first, wherever it is written: explicit keys win
    ref = msp.resolved_config({"loss.gamma": 0.5, "preset": "reference-code", "env": "acrobot"})
    assert "gamma = 0.5" in ref
    assert ref != msp.resolved_config({"loss.gamma": 0.5, "env": "acrobot"})


# ---- errors, with the command line's messages ----


def cli_message(*sets):
    r = subprocess.run([MSP, "train", "--print-config", *sets], capture_output=True, text=True)
    assert r.returncode == 2, r
    line = r.stderr.strip()
    assert line.startswith("msp: error: ")
    return line[len("msp: error: "):]


@needs_cli
@pytest.mark.parametrize("kv", ["network.featurs=8", "target_episodes=-3", "loss.gamma=banana", "setting=none",
                                "batch_size", "batch_size=0"])
def test_bad_set_raises_config_error_with_msps_message(kv):
    with pytest.raises(msp.ConfigError) as e:
        msp.resolved_config(None, set=[kv])
    assert isinstance(e.value, ValueError) and isinstance(e.value, msp.InputError)
    cli = cli_message("--set", kv)
    # a key's own check names where it was set; validate() names the key alone
    assert str(e.value) == (cli.replace("--set", "msp.train set", 1) if cli.startswith("--set") else cli)


@needs_cli
def test_bad_dict_values_raise_the_messages_of_a_file(tmp_path):
    cases = [({"network.featurs": 8}, "network.featurs = 8"),
             ({"target_episodes": "many"}, 'target_episodes = "many"'),
             ({"loss": {"gamma": True}}, "[loss]\ngamma = true"),
             ({"batch_size": 0}, "batch_size = 0")]
    for config, text in cases:
        with pytest.raises(msp.ConfigError) as e:
            msp.train(config, out=tmp_path / "never")
        f = tmp_path / "bad.toml"
        f.write_text(text + "\n")
        cli = cli_message("--config", str(f))
        # the same message, the file's name and line in place of "msp.train config"
        assert str(e.value).replace("msp.train config", "F") == cli.replace(f"{f}:1", "F").replace(f"{f}:2", "F") \
            .replace(str(f), "F"), (config, cli)
        assert not (tmp_path / "never").exists()


def test_bad_arguments_raise_type_errors(tmp_path):
    for config in ([("env", "acrobot")], 3, b"env"):
        with pytest.raises(TypeError):
            msp.train(config, out=tmp_path / "x")
    with pytest.raises(TypeError):
        msp.train({"env": ["acrobot"]}, out=tmp_path / "x")
    with pytest.raises(TypeError):
        msp.train({1: "acrobot"}, out=tmp_path / "x")
    with pytest.raises(TypeError):
        msp.train({}, out=tmp_path / "x", set={"seed": 1})
    with pytest.raises(msp.ConfigError, match="64 bits"):
        msp.train({"seed": 2**70}, out=tmp_path / "x")
    with pytest.raises(msp.ConfigError, match="does not exist"):
        msp.train(tmp_path / "missing.toml", out=tmp_path / "x")
    assert not (tmp_path / "x").exists()


def test_random_values_never_crash(tmp_path):
    # a little fuzzing of the conversion: every outcome is a run folder
    # prepared or a ConfigError / TypeError, never anything else
    import random
    rng = random.Random(29)
    keys = ["env", "seed", "batch_size", "loss.gamma", "network.features", "memory.kind", "setting", "nope", "a.b.c"]
    values = [0, -1, 1, 2**63 - 1, 2**63, 0.5, float("nan"), float("inf"), "", "acrobot", "lstm", True, None, [1],
              {"x": 1}, "\x00", "é"]
    for _ in range(300):
        cfg = {rng.choice(keys): rng.choice(values) for _ in range(rng.randint(1, 3))}
        try:
            msp.resolved_config(cfg)
        except (msp.ConfigError, TypeError):
            pass


def test_another_runs_folder_is_refused(py_run, tmp_path):
    d = tmp_path / "other"
    shutil.copytree(py_run, d)
    with pytest.raises(msp.RunFolderError, match="holds another run"):
        msp.train(dict(SMALL, seed=6), out=d, quiet=True)
    with pytest.raises(msp.RunFolderError, match="no config.toml"):
        msp.resume(tmp_path / "nothing")
    assert issubclass(msp.DamagedRunError, msp.RunFolderError)
    assert issubclass(msp.OutputError, OSError) and issubclass(msp.NonFiniteError, ArithmeticError)


def test_unwritable_folder_is_an_output_error(tmp_path):
    if os.geteuid() == 0:
        pytest.skip("root writes anywhere")
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        with pytest.raises(msp.OutputError):
            msp.train(SMALL, out=ro / "run", quiet=True)
    finally:
        ro.chmod(0o700)


# ---- progress ----


def test_progress_goes_to_stderr_unless_quiet(tmp_path, capfd):
    tiny = dict(SMALL, target_episodes=32)
    msp.train(tiny, out=tmp_path / "a", quiet=True)
    out, err = capfd.readouterr()
    assert out == "" and err == ""
    msp.train(tiny, out=tmp_path / "b")
    out, err = capfd.readouterr()
    assert out == ""
    assert f"msp: run finished in {tmp_path / 'b'}" in err


# ---- readers ----


def plain_lines(run):
    return [json.loads(x) for x in (run / "log.jsonl").read_text().splitlines()]


@needs_cli
@pytest.mark.parametrize("kind", ["target", "selfplay", "update", None])
def test_read_log_is_the_logs_text(cli_runs, kind):
    zst, plain = cli_runs
    lines = [x for x in plain_lines(plain) if kind is None or x["kind"] == kind]
    assert lines
    for run in (zst, plain):
        df = msp.read_log(run, kind=kind)
        assert len(df) == len(lines)
        assert df.attrs["partial_tail"] is False
        keys = []
        for x in lines:
            keys += [k for k in x if k not in keys]
        assert list(df.columns) == keys
        for i in (0, len(lines) // 2, len(lines) - 1):
            row = df.iloc[i]
            for k in keys:
                if k in lines[i]:
                    assert row[k] == lines[i][k], (k, i)
                else:
                    assert row[k] is None or pd.isna(row[k])
    target = msp.read_log(zst)
    assert list(target["episode"]) == list(range(1, SMALL["target_episodes"] + 1))
    # every value exactly as Python's json reads it (pandas' read_json rounds
    # floats unless precise_float=True)
    rewards = [x["reward"] for x in plain_lines(plain) if x["kind"] == "target"]
    assert list(target["reward"]) == rewards
    expect = pd.read_json(plain / "log.jsonl", lines=True, precise_float=True)
    expect = expect[expect.kind == "target"].reset_index(drop=True)
    assert (target["reward"].to_numpy() == expect["reward"].to_numpy()).all()


def test_read_log_of_a_missing_kind_is_empty(py_run):
    assert len(msp.read_log(py_run, kind="no-such-kind")) == 0


@pytest.mark.parametrize("fmt", ["jsonl", "jsonl.zst"])
def test_a_torn_last_line_is_skipped_while_unfinished(tmp_path, fmt):
    d = tmp_path / "run"
    msp.train(dict(SMALL, target_episodes=64, **{"log.format": fmt}), out=d, quiet=True)
    full = msp.read_log(d, kind=None)
    log = pathlib.Path(msp._msp.run_log_path(str(d)))
    with open(log, "ab") as f:
        f.write(b'{"kind": "target", "epi' if fmt == "jsonl" else b"\x28\xb5\x2f\xfd\x24")
    # finished: a torn line is damage
    if fmt == "jsonl":
        with pytest.raises(msp.LogError, match="unterminated last line of a finished run"):
            msp.read_log(d)
    (d / "summary.json").unlink()
    torn = msp.read_log(d, kind=None)
    assert len(torn) == len(full)
    assert torn.attrs["partial_tail"] is (fmt == "jsonl")


def test_malformed_lines_are_log_errors(tmp_path):
    d = tmp_path / "run"
    d.mkdir()
    (d / "log.jsonl").write_text('{"kind": "target", "episode": 1}\n[1, 2]\n')
    with pytest.raises(msp.LogError, match=r"log.jsonl:2: not a JSON object"):
        msp.read_log(d)
    (d / "log.jsonl").write_text('{"kind": "target"}\n{"episode": 2}\n')
    with pytest.raises(msp.LogError, match=r"log.jsonl:2: the line has no string \"kind\""):
        msp.read_log(d)
    with pytest.raises(msp.RunFolderError):
        msp.read_log(tmp_path / "none")
    (d / "log.jsonl").unlink()
    with pytest.raises(msp.RunFolderError, match="has no log"):
        msp.read_log(d)


def test_read_summary(py_run, tmp_path):
    s = msp.read_summary(py_run)
    assert s == json.loads((py_run / "summary.json").read_text())
    assert s["target_episodes"] == SMALL["target_episodes"]
    d = tmp_path / "unfinished"
    shutil.copytree(py_run, d)
    (d / "summary.json").unlink()
    with pytest.raises(msp.RunFolderError, match="has not finished"):
        msp.read_summary(d)


def test_read_exploration(py_run):
    ex = msp.read_exploration(py_run)
    import zstandard
    text = zstandard.ZstdDecompressor().stream_reader(open(py_run / "exploration.jsonl.zst", "rb"),
                                                      read_across_frames=True).read().decode()
    lines = [json.loads(x) for x in text.splitlines()]
    assert len(ex) == len(lines) > 0
    assert ex.attrs["sparse"] is True
    for i in (0, len(lines) - 1):
        assert ex.episode[i] == lines[i]["episode"]
        assert ex.start[i].dtype.name == "int32"
        assert list(ex.start[i]) == lines[i]["start_indices"]
        assert list(ex.end[i]) == lines[i]["end_indices"]


# ---- experiment folders ----


@pytest.fixture(scope="module")
def experiment(tmp_path_factory):
    if not MSP or not os.path.exists(MSP):
        pytest.skip("MSP_BINARY names no built msp")
    root = tmp_path_factory.mktemp("exp")
    f = root / "tiny.toml"
    f.write_text(textwrap.dedent("""\
        env = "mazebase-lightkey"
        target_episodes = 96
        batch_size = 16
        [network]
        features = 8
        [experiment]
        name = "tiny"
        settings = ["no-selfplay", "selfplay"]
        seeds = [1, 2]
        [report]
        window = 16
        checkpoints = [48, 96]
        """))
    subprocess.run([MSP, "experiment", str(f), "--out", str(root / "tiny"), "--jobs", "1", "-q"], check=True,
                   capture_output=True)
    return root / "tiny"


def test_read_experiment(experiment):
    e = msp.read_experiment(experiment)
    assert e.name == "tiny" and e.backend == "local"
    runs = e.runs
    assert list(runs["label"]) == ["no-selfplay", "no-selfplay", "selfplay", "selfplay"]
    assert list(runs["seed"]) == [1, 2, 1, 2]
    assert set(runs["state"]) == {"done"}
    assert e.report["window"] == 16 and e.report["checkpoints"] == [48, 96]
    r = e.rewards()
    assert len(r) == 4 * 96
    for _, run in runs.iterrows():
        mine = r[r.run == run["run"]]
        log = msp.read_log(run["dir"])
        assert list(mine["episode"]) == list(log["episode"])
        assert (mine["reward"].to_numpy() == log["reward"].to_numpy()).all()
        assert (mine["env_steps"].to_numpy() == log["env_steps"].to_numpy()).all()
    assert len(e.rewards("selfplay")) == 2 * 96
    with pytest.raises(msp.InputError, match="no label"):
        e.rewards("memory")
    wide = r[r.label == "selfplay"].pivot(index="episode", columns="seed", values="reward")
    assert wide.shape == (96, 2)


def test_an_unfinished_run_reads_as_msp_status_says(experiment, tmp_path):
    d = tmp_path / "tiny"
    shutil.copytree(experiment, d, symlinks=True)
    run = d / "runs" / "selfplay" / "seed-2"
    (run / "summary.json").unlink()
    e = msp.read_experiment(d)
    st = dict(zip(e.runs["run"], e.runs["state"]))
    assert st["selfplay/seed-2"] == "failed" and st["selfplay/seed-1"] == "done"
    status = subprocess.run([MSP, "experiment", "status", str(d)], capture_output=True, text=True)
    assert e.status_code == status.returncode


def test_write_report(experiment, tmp_path):
    d = tmp_path / "tiny"
    shutil.copytree(experiment, d, symlinks=True)
    s = msp.write_report(d, figures=False, resamples=200)
    assert pathlib.Path(s["report"]) == d / "report.md" and s["runs"] == 4
    cli = tmp_path / "cli"
    shutil.copytree(experiment, cli, symlinks=True)
    subprocess.run([MSP, "report", str(cli), "--no-figures", "--resamples", "200"], check=True, capture_output=True)
    assert (d / "report.md").read_text().replace(str(d), "D") == (cli / "report.md").read_text().replace(str(cli), "D")
    with pytest.raises(msp.InputError, match="not an experiment folder"):
        msp.read_experiment(tmp_path)


# ---- Ctrl-C and the GIL ----


@pytest.fixture(scope="module")
def long_uninterrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("long") / "run"
    msp.train(LONG, out=out, quiet=True)
    return out


def first_checkpoint(d):
    c = d / "checkpoints"
    return c.is_dir() and any(p.name.startswith("ckpt-") and ".safetensors" in p.name for p in c.iterdir())


def test_ctrl_c_in_the_process_raises_keyboard_interrupt_and_resumes_exactly(long_uninterrupted, tmp_path):
    # A Python thread runs while msp.train trains (the GIL is released): it
    # sees the first checkpoint with the run unfinished, then sends SIGINT.
    out = tmp_path / "run"
    seen = {}

    def watch():
        while not first_checkpoint(out) and train_running.is_set():
            time.sleep(0.005)
        seen["unfinished"] = not (out / "summary.json").exists()
        seen["train_running"] = train_running.is_set()
        if seen["train_running"]:
            os.kill(os.getpid(), signal.SIGINT)

    # Python's own SIGINT handler, even where the test runner was started
    # with SIGINT ignored (a background job), which Python then keeps
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    train_running = threading.Event()
    train_running.set()
    t = threading.Thread(target=watch, daemon=True)
    t.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            msp.train(LONG, out=out, quiet=True)
    finally:
        train_running.clear()
        t.join()
        signal.signal(signal.SIGINT, old)
    assert seen == {"unfinished": True, "train_running": True}
    assert not (out / "summary.json").exists()
    assert first_checkpoint(out)
    msp.resume(out, quiet=True)
    assert_same_run(long_uninterrupted, out)


CHILD = """
import signal, sys, msp
signal.signal(signal.SIGINT, signal.default_int_handler)  # also if started with SIGINT ignored
config = {config!r}
try:
    msp.train(config, out=sys.argv[1], quiet=True)
except KeyboardInterrupt:
    print("KeyboardInterrupt", flush=True)
    sys.exit(42)
print("finished", flush=True)
"""


def test_sigint_to_a_subprocess_leaves_the_run_resumable(long_uninterrupted, tmp_path):
    out = tmp_path / "run"
    child = subprocess.Popen([sys.executable, "-c", CHILD.format(config=LONG), str(out)], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    try:
        while not first_checkpoint(out) and child.poll() is None:
            time.sleep(0.005)
        child.send_signal(signal.SIGINT)
        stdout, stderr = child.communicate(timeout=600)
    finally:
        if child.poll() is None:
            child.kill()
    assert child.returncode == 42, (stdout, stderr)
    assert stdout == "KeyboardInterrupt\n"
    assert not (out / "summary.json").exists()
    # the same call again resumes the run to its end, byte-identically
    r = subprocess.run([sys.executable, "-c", CHILD.format(config=LONG), str(out)], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout == "finished\n", r
    assert_same_run(long_uninterrupted, out)


# ---- pandas is optional ----


def test_import_without_pandas_and_a_clear_error(tmp_path, py_run):
    code = textwrap.dedent(f"""
        import sys
        sys.modules["pandas"] = None  # as if python3-pandas were not installed
        import msp
        print(msp.read_summary({str(py_run)!r})["target_episodes"])
        try:
            msp.read_log({str(py_run)!r})
        except ImportError as e:
            print(e)
        """)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    lines = r.stdout.splitlines()
    assert lines[0] == str(SMALL["target_episodes"])
    assert "python3-pandas" in lines[1]


def test_importing_msp_leaves_the_interpreters_malloc_alone():
    # Note [tuned at start]: the extension loads with MSP_MALLOC=default and restores the environment.
    assert msp._msp.allocator_tuning_at_start() == "declined (MSP_MALLOC=default)"
    code = "import os, msp; print(os.environ.get('MSP_MALLOC'), msp._msp.allocator_tuning_at_start())"
    env = dict(os.environ)
    env.pop("MSP_MALLOC", None)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    assert out.strip() == "None declined (MSP_MALLOC=default)"
    env["MSP_MALLOC"] = "mine"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    assert out.strip() == "mine declined (MSP_MALLOC=default)"
