#!/usr/bin/python3
"""Instructions per environment step of a trainer run, by piece, from two callgrind profiles.

Usage:
  step_costs.py SHORT.out LONG.out STEPS_SHORT STEPS_LONG [--top N] [--json]
  step_costs.py --self-test   (synthetic profiles with known costs; needs callgrind_annotate)

SHORT.out and LONG.out are `valgrind --tool=callgrind` outputs of the same
command at two run lengths (e.g. `msp bench ... --seconds 0` and `--seconds
20`, or `msp train` with two `target_episodes`); STEPS_* are the environment
steps each ran beyond what both share (a number, or an `msp bench --json`
file: its measured "steps", since both runs share the one warm-up cycle; or a
run folder's summary.json: its "env_steps"). Every figure is
(cost in LONG - cost in SHORT) / (STEPS_LONG - STEPS_SHORT): start-up,
construction and the shared first cycle cancel.

Costs are callgrind_annotate's inclusive costs (`--inclusive=yes`) of a few
root functions, chosen so that the "piece" rows do not overlap (each root is
called only from its own phase); the "of which" rows cut across them (the
allocator, libm, RNG, libc's memory copies and the named parameter lookups,
wherever they are called from) and use self costs, or inclusive costs of
leaves. Only Debian's python3 and valgrind's callgrind_annotate are needed.
"""
import json
import re
import subprocess
import sys

# The row regexes match the function names as callgrind_annotate prints them,
# without the file prefix and the object suffix.
# An environment class, plain (envs::MazeBaseLightKey) or the classic-control
# template (envs::ClassicControlEnv<envs::Acrobot, envs::AcrobotState>).
ENV = r"^envs::(\w+|ClassicControlEnv<[\w:, ]+>)::"
ENV_STEP = ENV + r"step\(int\)$"
ENV_RESET = ENV + r"reset\(envs::Rng&\)$"
ENV_OBSERVE = ENV + r"observe\(envs::Observation&\) const$"
ENV_SNAPSHOT = ENV + r"(snapshot\(\) const|restore\(envs::Snapshot const&\))$"
ACT = r"^selfplay::Agent<float>::act\("
SAMPLE = r"^int selfplay::kernels::sample_softmax<float>\("
BUFFER = r"^selfplay::StepBuffer::(add_step|add_reward|end_episode)\("
MEMORY_ROLLOUT = (r"^selfplay::(EpisodicMemory<float>::write\(|Agent<float>::encode\(|"
                  r"Trainer::window_(before|after)_episode\(|Trainer::window_begin_batch\(|"
                  r"Trainer::flush_pending_write\(|Reservoir::offer\()")
EPISODES = r"^selfplay::Trainer::(target|selfplay)_episode\(selfplay::Observer&\)$"
UPDATES = r"^selfplay::Trainer::update_(alice|bob)\(selfplay::Observer&\)$"
UPDATE_FORWARD = (r"^(selfplay::Agent<float>::(forward_batch|encodings_batch)\(|"
                  r"selfplay::LossTerms<float> selfplay::update_loss<float>\(|"
                  r"selfplay::EpisodicMemory<float>::(window|batch)_summaries\(|"
                  r"autograd::BasicTensor<float> autograd::sparse_matmul<float>\()")
BACKWARD = r"^autograd::BasicTensor<float>::backward\(autograd::BackwardOptions\) const$"
OPTIMIZER = (r"^(nn::optim::Optimizer<float>::zero_grad\(\)|nn::optim::BasicAdam<float>::step\(\)|"
             r".*grad_norm_and_clip.*|.*check_finite_params.*)$")
# grad_norm_and_clip and check_finite_params are inlined into apply_update:
# its self cost is theirs (and the record's few fields).
APPLY_UPDATE = r"^selfplay::Trainer::apply_update\("
REFRESH = r"^selfplay::Agent<float>::refresh\(\)$"
RUN_BATCH = r"^selfplay::Trainer::run_batch\(selfplay::Observer&\)$"
# msp train only: the observer's records (formatting, the log's frames and
# their compression) and the checkpoints.
# The records reach the observer inside run_batch (episodes, updates); the
# batch's lines go to the log writer after it.
LOG_EPISODE = r"^experiments::BatchLog::on_(target|selfplay)\("
LOG_UPDATE = r"^experiments::BatchLog::on_update\("
LOG_AFTER = (r"^(experiments::BatchLog::take\(|experiments::LogWriter::add\(|"
             r"experiments::\(anonymous namespace\)::RunSession::progress_line\(\))")
CHECKPOINT = r"^experiments::\(anonymous namespace\)::RunSession::checkpoint\(bool\)$"

ALLOC_INCL = r"^(malloc|free|calloc|realloc|cfree)$"
ALLOC_SELF = r"^operator (new|delete)(\[\])?\("
LIBM_SELF = r"^(__ieee754_\w+|__\w+_fma|pow|exp|expf|log|logf|cos|sin|sincos|tanh|tanhf)(@@GLIBC_[\d.]+)?$"
RNG_SELF = (r"^(envs::Rng::|std::mersenne_twister_engine<|.*generate_canonical<|"
            r".*uniform_real_distribution|.*uniform_int_distribution|nn::init::uniform01)")
MEMCOPY_SELF = r"^__(memset|memcpy|memmove|memcmp|memchr)\w*$"
LOOKUP_INCL = r"^nn::BasicModule<float>::parameter\(std::__cxx11::basic_string<.*> const&\) const$"
LOOKUP_SELF = (r"^(nn::BasicModule<float>::parameter\(std::__cxx11::basic_string<.*> const&\)|"
               r"nn::BasicLinear<float>::(weight|bias)\(\)( const)?)$")


def load(path, inclusive):
    """Function -> Ir of one callgrind output (inclusive or self); and the program total."""
    out = subprocess.run(
        ["callgrind_annotate", f"--inclusive={'yes' if inclusive else 'no'}", "--threshold=100", path],
        capture_output=True, text=True, check=True).stdout
    costs, total = {}, 0
    for line in out.splitlines():
        m = re.match(r"\s*([\d,]+) \(\s*[\d.]+%\)\s+(.*)$", line)
        if not m:
            continue
        value, name = int(m.group(1).replace(",", "")), m.group(2)
        if name == "PROGRAM TOTALS":
            total = value
            continue
        # "file:function [object]" -> "function"; a function inlined from
        # several files is listed once per file: self costs add up (inclusive
        # costs of such functions are not used).
        name = name[4:] if name.startswith("???:") else re.sub(r"^[^:]*:", "", name, count=1)
        name = re.sub(r" \[/[^\]]*\]$", "", name)
        costs[name] = costs.get(name, 0) + value
    return total, costs


def steps_of(arg):
    if arg.endswith(".json"):
        with open(arg, encoding="utf-8") as f:
            j = json.load(f)
        return int(j["env_steps"] if "env_steps" in j else j["steps"])
    return int(arg)


def step_costs(short, long_, n, top=15):
    """The rows of the table: per-step costs of the pieces, the "of which" rows, the top self costs."""
    ta, inc_a = load(short, True)
    tb, inc_b = load(long_, True)
    _, self_a = load(short, False)
    _, self_b = load(long_, False)
    inc = {k: (inc_b.get(k, 0) - inc_a.get(k, 0)) / n for k in set(inc_a) | set(inc_b)}
    slf = {k: (self_b.get(k, 0) - self_a.get(k, 0)) / n for k in set(self_a) | set(self_b)}
    total = (tb - ta) / n

    def incl(rx):
        return sum(v for k, v in inc.items() if re.search(rx, k))

    def self_(rx):
        return sum(v for k, v in slf.items() if re.search(rx, k))

    rows = []
    episodes, updates, run_batch = incl(EPISODES), incl(UPDATES), incl(RUN_BATCH)
    rollout = [
        ("environment step", incl(ENV_STEP)),
        ("environment reset (map generation)", incl(ENV_RESET)),
        ("observation", incl(ENV_OBSERVE)),
        ("snapshot / restore (self-play)", incl(ENV_SNAPSHOT)),
        ("policy forward (`Agent::act` without sampling)", incl(ACT) - incl(SAMPLE)),
        ("sampling (softmax, RNG draw)", incl(SAMPLE)),
        ("step buffer", incl(BUFFER)),
        ("memory in the rollout (write, encode, window)", incl(MEMORY_ROLLOUT)),
    ]
    rows += rollout
    log_episode, log_update, log_after = incl(LOG_EPISODE), incl(LOG_UPDATE), incl(LOG_AFTER)
    rows.append(("rest of the episode loops", episodes - log_episode - sum(v for _, v in rollout)))
    update = [
        ("update forward (tape: batch forward, loss)", incl(UPDATE_FORWARD)),
        ("backward", incl(BACKWARD)),
        ("optimizer (zero_grad, gradient norm, Adam, finite checks)", incl(OPTIMIZER) + self_(APPLY_UPDATE)),
        ("refresh (rollout copies of the weights)", incl(REFRESH)),
    ]
    rows += update
    rows.append(("rest of the updates (buffers, memory rows, records)",
                 updates - log_update - sum(v for _, v in update)))
    rows.append(("rest of `run_batch`", run_batch - episodes - updates))
    checkpoint = incl(CHECKPOINT)
    if log_episode or log_update or log_after or checkpoint:
        rows.append(("logging: the records (formatting)", log_episode + log_update))
        rows.append(("logging: the batch's lines to the log (frames, zstd), progress", log_after))
        rows.append(("checkpoints", checkpoint))
    rows.append(("outside `run_batch` (bench or train loop)", total - run_batch - log_after - checkpoint))
    of_which = [
        ("allocation (malloc, calloc incl. its zeroing, free, new, delete)", incl(ALLOC_INCL) + self_(ALLOC_SELF)),
        ("libm (self)", self_(LIBM_SELF)),
        ("RNG outside `sample_softmax` (self)", self_(RNG_SELF)),
        ("libc memset / memcpy / memmove / memcmp (self)", self_(MEMCOPY_SELF)),
        ("named parameter lookups (`BasicModule::parameter(name)`)", incl(LOOKUP_INCL) + self_(LOOKUP_SELF)),
    ]
    tops = sorted(slf.items(), key=lambda kv: -kv[1])[:top]
    return {"steps": n, "total": total, "rows": rows, "of_which": of_which, "top_self": tops}


# --self-test: two synthetic callgrind profiles of a made-up trainer whose
# costs per step are known, at 10 and 30 steps, with a start-up cost that
# must cancel. Each function: (file, self cost as (fixed, per step), callees).
SELF_TEST_TREE = {
    "main": ("???", (1000, 0), ["selfplay::Trainer::run_batch(selfplay::Observer&)"]),
    "selfplay::Trainer::run_batch(selfplay::Observer&)": (
        "???", (0, 0), ["selfplay::Trainer::target_episode(selfplay::Observer&)",
                        "selfplay::Trainer::update_bob(selfplay::Observer&)"]),
    "selfplay::Trainer::target_episode(selfplay::Observer&)": (
        "???", (0, 2), ["envs::Acrobot::step(int)",
                        "selfplay::Agent<float>::act(envs::Observation const&, envs::Observation const*, "
                        "float const*, std::mt19937_64&)"]),
    "envs::Acrobot::step(int)": ("???", (0, 37), ["__cos_fma"]),
    "__cos_fma": ("./math/s_sin.c", (0, 3), []),
    "selfplay::Agent<float>::act(envs::Observation const&, envs::Observation const*, float const*, "
    "std::mt19937_64&)": ("???", (0, 20), ["int selfplay::kernels::sample_softmax<float>(float const*, int, "
                                            "std::mt19937_64&)"]),
    "int selfplay::kernels::sample_softmax<float>(float const*, int, std::mt19937_64&)": ("???", (0, 5), []),
    "selfplay::Trainer::update_bob(selfplay::Observer&)": (
        "???", (0, 1), ["selfplay::Agent<float>::forward_batch(selfplay::StepBuffer const&, "
                        "autograd::BasicTensor<float> const&) const",
                        "autograd::BasicTensor<float>::backward(autograd::BackwardOptions) const"]),
    "selfplay::Agent<float>::forward_batch(selfplay::StepBuffer const&, autograd::BasicTensor<float> const&) const": (
        "???", (0, 8), []),
    "autograd::BasicTensor<float>::backward(autograd::BackwardOptions) const": ("???", (0, 7), ["malloc"]),
    "malloc": ("./malloc/./malloc/malloc.c", (0, 3), []),
}
SELF_TEST_EXPECTED = {
    "environment step": 40, "policy forward (`Agent::act` without sampling)": 20,
    "sampling (softmax, RNG draw)": 5, "rest of the episode loops": 2,
    "update forward (tape: batch forward, loss)": 8, "backward": 10,
    "rest of the updates (buffers, memory rows, records)": 1, "outside `run_batch` (bench or train loop)": 0,
    "allocation (malloc, calloc incl. its zeroing, free, new, delete)": 3, "libm (self)": 3,
}


def write_self_test_profile(path, steps):
    tree = SELF_TEST_TREE

    def inclusive(fn):
        fixed, per = tree[fn][1]
        return fixed + per * steps + sum(inclusive(c) for c in tree[fn][2])

    lines = ["version: 1", "creator: callgrind-3.19.0", "positions: line", "events: Ir",
             f"summary: {inclusive('main')}", ""]
    for fn, (fl, (fixed, per), callees) in tree.items():
        lines += [f"fl={fl}", f"fn={fn}", f"1 {fixed + per * steps}"]
        for c in callees:
            lines += [f"cfl={tree[c][0]}", f"cfn={c}", "calls=1 1", f"1 {inclusive(c)}"]
        lines.append("")
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(lines))


def self_test():
    import shutil
    import tempfile
    if shutil.which("callgrind_annotate") is None:
        print("step_costs self-test: skipped (callgrind_annotate not found; Debian's valgrind has it)")
        return 77  # CTest's SKIP_RETURN_CODE
    with tempfile.TemporaryDirectory() as d:
        short, long_ = f"{d}/short.out", f"{d}/long.out"
        write_self_test_profile(short, 10)
        write_self_test_profile(long_, 30)
        r = step_costs(short, long_, 20)
    got = dict(r["rows"]) | dict(r["of_which"])
    bad = [f"{k}: {got.get(k)} != {v}" for k, v in SELF_TEST_EXPECTED.items() if abs(got.get(k, -1) - v) > 1e-9]
    if abs(r["total"] - 86) > 1e-9:
        bad.append(f"total: {r['total']} != 86")
    if bad:
        print("step_costs self-test: FAILED: " + "; ".join(bad), file=sys.stderr)
        return 1
    print(f"step_costs self-test: passed ({len(SELF_TEST_EXPECTED) + 1} figures)")
    return 0


def main(argv):
    if argv == ["--self-test"]:
        return self_test()
    top = 15
    as_json = "--json" in argv
    argv = [a for a in argv if a != "--json"]
    if "--top" in argv:
        i = argv.index("--top")
        top = int(argv[i + 1])
        del argv[i:i + 2]
    if len(argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    short, long_, s_short, s_long = argv
    n = steps_of(s_long) - steps_of(s_short)
    if n <= 0:
        print("step_costs: the long run must have more steps", file=sys.stderr)
        return 2
    r = step_costs(short, long_, n, top)
    if as_json:
        print(json.dumps(r))
        return 0
    total, rows, of_which, tops = r["total"], r["rows"], r["of_which"], r["top_self"]
    print(f"{n} steps apart; {total:,.0f} instructions per environment step\n")
    print("| piece | Ir / step | share |\n|---|---:|---:|")
    for name, v in rows:
        print(f"| {name} | {v:,.0f} | {100 * v / total:.1f}% |")
    print(f"| **total** | **{total:,.0f}** | 100% |")
    print("| *of which, across the pieces:* | | |")
    for name, v in of_which:
        print(f"| {name} | {v:,.0f} | {100 * v / total:.1f}% |")
    print(f"\ntop {top} functions by self cost (Ir / step):\n")
    for name, v in tops:
        print(f"{v:9,.0f} {100 * v / total:5.1f}%  {name[:160]}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
