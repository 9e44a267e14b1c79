#!/usr/bin/python3
"""Where a trainer workload's time goes, by sampled CPU time: Linux perf's
flat profile of `msp bench` grouped into the pieces of docs/performance.md.

Usage:
  perf record -F 2000 -o W.perf build/bin/msp bench --workload W --seconds 10 --warmup 1
  perf report -i W.perf --stdio --no-children --sort symbol -g none --percent-limit 0 > W.txt
  time_shares.py W.txt [--top N]
  time_shares.py --self-test

callgrind (step_costs.py) counts instructions, which do not depend on the
load; this counts time, which is what the issue's targets are about: libm's
cos, sin and pow (the Acrobot dynamics) cost more time per instruction than
the trainer's loops. Self time only: the binary has no frame pointers, so
perf's call graphs are not used; a symbol is put in a piece by its name
(PIECES, first match wins). libm's cos, sin, sincos and pow are the
environment's (no trainer code calls them per step; Adam's two pow calls per
update are a rounding error), exp in double is sample_softmax's, the
allocator and libc's memory copies are listed apart (they serve every
piece).
"""
import re
import sys

PIECES = [
    ("environment (envs::, and libm's cos, sin, sincos, pow)",
     r"^(envs::|__(cos|sin|sincos)_fma$|__ieee754_pow|pow@@|__pow|cos@@|sin@@|sincos@@|__sin$|__cos$)"),
    ("the bench worker's loop (env-* workloads: the environment's step inlined into it, the action draws)",
     r"^experiments::\(anonymous namespace\)::Bench\w*Worker::"),
    ("rollout network (selfplay::kernels, Agent::act/logits/encode)",
     r"^(void |int |double )?selfplay::(kernels::|Agent<float>::(act|logits|encode)\b)"),
    ("sampling's exp (double) and RNG draws",
     r"^(__ieee754_exp_fma|__exp_fma|exp@@|std::mersenne_twister_engine|nn::init::uniform01)"),
    ("episodic memory in the rollout (EpisodicMemory, window, reservoir)",
     r"^(void )?selfplay::(EpisodicMemory|TupleWindow|Reservoir|Trainer::window_)"),
    ("step buffer and the episode loops (StepBuffer, Trainer)", r"^selfplay::(StepBuffer|Trainer::)"),
    ("update: Eigen products (gebp, packing, gemv)", r"^(void )?Eigen::internal::"),
    ("update: allocator, memset, memcpy", r"^(_int_malloc|_int_free|malloc|free|cfree|calloc|__(memset|memcpy|memmove)\w*|"
     r"operator (new|delete)|malloc_consolidate|unlink_chunk)"),
    ("update: tape ops, losses, optimizer, expf/logf (autograd::, nn::, the rest of selfplay::)", r"."),
]


def parse(text):
    """[(percent, symbol)] of a `perf report --stdio --no-children --sort symbol -g none` listing."""
    rows = []
    for line in text.splitlines():
        m = re.match(r"\s*([\d.]+)%\s+\[[.k]\]\s+(.*?)\s*$", line)
        if m:  # newer perf adds columns ("-      -") after the symbol, two or more spaces apart
            rows.append((float(m.group(1)), re.split(r"\s{2,}", m.group(2))[0]))
    return rows


def shares(rows):
    out = {name: 0.0 for name, _ in PIECES}
    for pct, sym in rows:
        for name, rx in PIECES:
            if re.search(rx, sym):
                out[name] += pct
                break
    return out


def table(rows, top):
    total = sum(p for p, _ in rows)
    lines = ["| piece | share of the samples |", "|---|---:|"]
    for name, v in shares(rows).items():
        lines.append(f"| {name} | {v / total:.1%} |")
    lines.append(f"| **total** ({total:.1f}% of the samples listed) | 100% |")
    lines.append("")
    lines.append(f"top {top} symbols by self time:")
    for pct, sym in sorted(rows, reverse=True)[:top]:
        lines.append(f"    {pct / total:6.1%}  {sym[:110]}")
    return "\n".join(lines)


def self_test():
    text = """# comment
    40.00%  [.] __cos_fma
    10.00%  [.] envs::ClassicControlEnv<envs::Acrobot, envs::AcrobotState>::step      -      -
     5.00%  [.] pow@@GLIBC_2.29
    10.00%  [.] void selfplay::kernels::detail::dense_features_fixed<float, 6>
     5.00%  [.] __ieee754_exp_fma
    20.00%  [.] Eigen::internal::gebp_kernel<float, float, long>::operator()
     5.00%  [.] __memset_avx2_unaligned_erms
     5.00%  [.] autograd::log_softmax<float>
"""
    s = shares(parse(text))
    want = [55.0, 0.0, 10.0, 5.0, 0.0, 0.0, 20.0, 5.0, 5.0]
    got = [s[name] for name, _ in PIECES]
    if got != want:
        sys.exit(f"time_shares self-test: got {got}, want {want}")
    print("time_shares self-test: passed")


def main(argv):
    if argv[1:] == ["--self-test"]:
        self_test()
        return
    top = int(argv[argv.index("--top") + 1]) if "--top" in argv else 15
    with open(argv[1], encoding="utf-8") as f:
        print(table(parse(f.read()), top))


if __name__ == "__main__":
    main(sys.argv)
