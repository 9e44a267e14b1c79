#!/usr/bin/python3
"""Recomputes every case of test/data/reference/torch_golden.json with PyTorch.

Each case of the file stores its inputs (tensors, options, the objective it
differentiates) and PyTorch's outputs. This script reads the inputs, recomputes
the outputs with the installed torch in float64, and compares them with the
committed values: it prints the worst absolute deviation of every case and
exits 1 if any exceeds the tolerance (default 1e-12), 0 otherwise.

    python3 scripts/regen-torch-golden.py [--file F] [--tol 1e-12] [--write OUT] [--add-missing]

--add-missing first adds every case of INPUTS the file does not have yet
(inputs drawn from a generator seeded with the file's seed plus the case's
offset, outputs from its function) and rewrites --file, leaving every other
case as it was, then checks as usual.

--write OUT writes the recomputed file (same inputs, same layout: json.dumps
with indent=1, which is byte for byte the committed file's layout) with the
installed torch's version in "about". A new case: add its inputs to the file
and its function to CASES below; the check reports it as a structure mismatch
(its outputs are missing) and --write fills them in. Usually run through
scripts/regen-torch-golden.sh, which installs Debian's python3-torch first.

Exit codes: 0 reproduced, 1 a deviation above the tolerance, 2 bad input
(missing file, unknown case, missing torch).
"""

import argparse
import copy
import json
import math
import os
import sys

try:
    import torch
except ImportError:  # pragma: no cover - reported as bad input
    sys.stderr.write("regen-torch-golden: PyTorch is not installed (apt-get install python3-torch, "
                     "or run scripts/regen-torch-golden.sh)\n")
    sys.exit(2)

torch.set_default_dtype(torch.float64)
F64 = torch.float64


def t(v, grad=False):
    """A float64 tensor from a (nested) list; a leaf requiring grad if asked."""
    x = torch.tensor(v, dtype=F64)
    if grad:
        x.requires_grad_(True)
    return x


def L(x):
    """A tensor back to (nested) Python floats, or a float for a 0-d tensor."""
    x = x.detach()
    return x.item() if x.dim() == 0 else x.tolist()


# --------------------------------------------------------------------------
# One function per case: takes the committed case, returns the recomputed one
# (inputs copied, outputs replaced).

def case_linear(c):
    out = copy.deepcopy(c)
    x, w, b = t(c["x"], True), t(c["weight"], True), t(c["bias"], True)
    y = torch.nn.functional.linear(x, w, b)
    y.backward(t(c["upstream"]))
    out.update(y=L(y), grad_x=L(x.grad), grad_weight=L(w.grad), grad_bias=L(b.grad))
    return out


def case_elementwise(c):
    out = copy.deepcopy(c)
    ops = {"relu": torch.relu, "tanh": torch.tanh, "sigmoid": torch.sigmoid, "exp": torch.exp, "log": torch.log}
    if set(c["results"]) != set(ops):
        raise KeyError("elementwise: unexpected ops " + ", ".join(sorted(c["results"])))
    for name, op in ops.items():
        r = c["results"][name]
        x = t(r.get("x", c["x"]), True)  # log has its own (positive) input
        y = op(x)
        y.backward(t(c["upstream"]))
        out["results"][name]["y"] = L(y)
        out["results"][name]["grad_x"] = L(x.grad)
    return out


def case_softmax(c):
    out = copy.deepcopy(c)
    ops = {"softmax": lambda x: torch.softmax(x, dim=1), "log_softmax": lambda x: torch.log_softmax(x, dim=1)}
    if set(c["results"]) != set(ops):
        raise KeyError("softmax: unexpected ops " + ", ".join(sorted(c["results"])))
    for name, op in ops.items():
        x = t(c["x"], True)
        y = op(x)
        y.backward(t(c["upstream"]))
        out["results"][name]["y"] = L(y)
        out["results"][name]["grad_x"] = L(x.grad)
    return out


def case_categorical(c):
    # The case names no objective; grad_logits is d/dlogits of
    # sum(log_prob(actions)) + 0.5 * sum(entropy()) (what test/nn/golden_test.cpp checks).
    out = copy.deepcopy(c)
    logits = t(c["logits"], True)
    dist = torch.distributions.Categorical(logits=logits)
    lp = dist.log_prob(torch.tensor(c["actions"], dtype=torch.long))
    ent = dist.entropy()
    (lp.sum() + 0.5 * ent.sum()).backward()
    out.update(log_prob=L(lp), entropy=L(ent), grad_logits=L(logits.grad))
    return out


def case_losses(c):
    # Both losses with the default mean reduction (SmoothL1 with beta 1).
    out = copy.deepcopy(c)
    target = t(c["target"])
    for name, fn in (("smooth_l1", torch.nn.functional.smooth_l1_loss), ("mse", torch.nn.functional.mse_loss)):
        p = t(c["pred"], True)
        loss = fn(p, target)
        loss.backward()
        out[name] = L(loss)
        out["grad_" + name] = L(p.grad)
    return out


def case_lstm(c):
    # One torch.nn.LSTM layer (gates i, f, g, o), inputs [T][B][features].
    # Objective: sum_t sum(output_t * up_t) + sum(h_n * up_h) + sum(c_n * up_c).
    out = copy.deepcopy(c)
    if c["gate_order"] != "i,f,g,o":
        raise KeyError("lstm: gate order " + c["gate_order"])
    lstm = torch.nn.LSTM(c["input_size"], c["hidden_size"], num_layers=1).to(F64)
    with torch.no_grad():
        lstm.weight_ih_l0.copy_(t(c["weight_ih"]))
        lstm.weight_hh_l0.copy_(t(c["weight_hh"]))
        lstm.bias_ih_l0.copy_(t(c["bias_ih"]))
        lstm.bias_hh_l0.copy_(t(c["bias_hh"]))
    x, h0, c0 = t(c["x"], True), t(c["h0"], True), t(c["c0"], True)
    y, (hn, cn) = lstm(x, (h0.unsqueeze(0), c0.unsqueeze(0)))
    hn, cn = hn.squeeze(0), cn.squeeze(0)
    obj = (y * t(c["upstream_output"])).sum() + (hn * t(c["upstream_h"])).sum() + (cn * t(c["upstream_c"])).sum()
    obj.backward()
    out.update(output=L(y), h_n=L(hn), c_n=L(cn), grad_x=L(x.grad), grad_h0=L(h0.grad), grad_c0=L(c0.grad),
               grad_weight_ih=L(lstm.weight_ih_l0.grad), grad_weight_hh=L(lstm.weight_hh_l0.grad),
               grad_bias_ih=L(lstm.bias_ih_l0.grad), grad_bias_hh=L(lstm.bias_hh_l0.grad))
    return out


OPTIMIZERS = {"adam": torch.optim.Adam, "sgd": torch.optim.SGD, "rmsprop": torch.optim.RMSprop}


def case_optim(c):
    # Each run: one parameter p (starting at p0), the named optimizer with the
    # run's options (PyTorch defaults otherwise), a number of steps on
    # sum(A * p * p) + sum(C * p); params_after_each_step[k] is p after step k+1.
    out = copy.deepcopy(c)
    if c["objective"] != "sum(A*p*p) + sum(C*p)":
        raise KeyError("optim: objective " + c["objective"])
    A, C = t(c["A"]), t(c["C"])
    for name, run in c["runs"].items():
        kind = name.split("_")[0]
        if kind not in OPTIMIZERS:
            raise KeyError("optim: unknown optimizer in run " + name)
        p = t(c["p0"], True)
        opt = OPTIMIZERS[kind]([p], **run["options"])
        after = []
        for _ in range(len(run["params_after_each_step"])):
            opt.zero_grad()
            ((A * p * p).sum() + (C * p).sum()).backward()
            opt.step()
            after.append(L(p))
        out["runs"][name]["params_after_each_step"] = after
    return out


def case_reinforce_reference_loss(c):
    # The reference code's loss for one episode (documented in
    # docs/reference-code.md, "Returns and losses"): features relu(W1 x + b1),
    # actor logits Wa h + ba, critic Wc h + bc; G_t = r_t + gamma G_{t+1};
    # G^ = (G - mean G) / (population std G + float32 eps); actor
    # sum_t -log pi(a_t) (G^_t - V_t) gamma^t with V detached; critic
    # sum_t smooth_l1(V_t, G^_t); loss = actor + lam * critic.
    out = copy.deepcopy(c)
    gamma, lam = c["gamma"], c["lam"]
    W1, b1 = t(c["W1"], True), t(c["b1"], True)
    Wa, ba = t(c["Wa"], True), t(c["ba"], True)
    Wc, bc = t(c["Wc"], True), t(c["bc"], True)
    X = t(c["X"])
    actions = torch.tensor(c["actions"], dtype=torch.long)
    rewards = c["rewards"]
    G, run = [0.0] * len(rewards), 0.0
    for k in reversed(range(len(rewards))):
        run = rewards[k] + gamma * run
        G[k] = run
    Gt = t(G)
    Gn = (Gt - Gt.mean()) / (Gt.std(unbiased=False) + float(torch.finfo(torch.float32).eps))
    h = torch.relu(X @ W1.T + b1)
    logits = h @ Wa.T + ba
    V = (h @ Wc.T + bc).squeeze(1)
    logp = torch.distributions.Categorical(logits=logits).log_prob(actions)
    w = t([gamma ** k for k in range(len(rewards))])
    actor = (-logp * (Gn - V.detach()) * w).sum()
    critic = torch.nn.functional.smooth_l1_loss(V, Gn, reduction="sum")
    loss = actor + lam * critic
    loss.backward()
    out.update(returns=L(Gt), normalized_returns=L(Gn), loss=L(loss), actor_loss=L(actor), critic_loss=L(critic),
               grad_W1=L(W1.grad), grad_b1=L(b1.grad), grad_Wa=L(Wa.grad), grad_ba=L(ba.grad), grad_Wc=L(Wc.grad),
               grad_bc=L(bc.grad))
    return out


# --------------------------------------------------------------------------
# Cases added after the file was delivered (issue 30): their inputs are drawn
# here from a torch.Generator seeded with the file's seed plus the case's
# offset (INPUTS), so --add-missing can create them; their outputs come from
# the case functions like every other case.

REDUCTIONS = ("none", "mean", "sum")
F = torch.nn.functional


def _grads(loss, upstream, *leaves):
    """Backward of loss (times upstream for reduction none); the leaves' grads."""
    (loss if upstream is None else (loss * upstream).sum()).backward()
    return [L(x.grad) if x.grad is not None else None for x in leaves]


def inputs_class_losses(g):
    n, k = 6, 4
    return {"logits": L(2 * torch.randn(n, k, generator=g)),
            "target": torch.randint(0, k, (n,), generator=g).tolist(),
            "weight": L(0.5 + torch.rand(k, generator=g)),
            "label_smoothing": 0.15,
            "upstream": L(torch.randn(n, generator=g))}


def case_class_losses(c):
    # cross_entropy(logits, target) and nll_loss(logits, target) (the logits
    # taken as log-probabilities) with and without the class weights and the
    # label smoothing, each with reduction none, mean and sum. `loss` is the
    # loss; `grad_input` the gradient of the loss (mean, sum) or of
    # sum(loss * upstream) (none).
    out = copy.deepcopy(c)
    target = torch.tensor(c["target"], dtype=torch.long)
    weight, s = t(c["weight"]), c["label_smoothing"]
    variants = {
        "cross_entropy": lambda x, r: F.cross_entropy(x, target, reduction=r),
        "cross_entropy_weighted": lambda x, r: F.cross_entropy(x, target, weight=weight, reduction=r),
        "cross_entropy_smoothed": lambda x, r: F.cross_entropy(x, target, reduction=r, label_smoothing=s),
        "cross_entropy_weighted_smoothed":
            lambda x, r: F.cross_entropy(x, target, weight=weight, reduction=r, label_smoothing=s),
        "nll_loss": lambda x, r: F.nll_loss(x, target, reduction=r),
        "nll_loss_weighted": lambda x, r: F.nll_loss(x, target, weight=weight, reduction=r),
    }
    out["results"] = {}
    for name, fn in variants.items():
        out["results"][name] = {}
        for r in REDUCTIONS:
            x = t(c["logits"], True)
            loss = fn(x, r)
            (gx,) = _grads(loss, t(c["upstream"]) if r == "none" else None, x)
            out["results"][name][r] = {"loss": L(loss), "grad_input": gx}
    return out


def inputs_class_losses_ignore_index(g):
    n, k = 7, 4
    target = torch.randint(0, k, (n,), generator=g)
    target[1] = target[4] = -100  # PyTorch's default ignore_index
    ignore_class = 2
    target[5] = ignore_class
    return {"logits": L(2 * torch.randn(n, k, generator=g)),
            "target": target.tolist(),
            # The same targets with the -100 rows set to ignore_class: a target
            # outside [0, K) that is not the ignore_index is an error.
            "target_ignore_class": torch.where(target == -100, ignore_class, target).tolist(),
            "weight": L(0.5 + torch.rand(k, generator=g)),
            "label_smoothing": 0.15,
            "ignore_class": ignore_class,
            "upstream": L(torch.randn(n, generator=g))}


def case_class_losses_ignore_index(c):
    # As class_losses, with rows left out by ignore_index: the default -100
    # (two rows of "target"), and "ignore_class" as the ignore_index of the
    # *_ignore_class variants (a real class; their targets are
    # "target_ignore_class", where that class's rows are left out).
    out = copy.deepcopy(c)
    target = torch.tensor(c["target"], dtype=torch.long)
    target_ic = torch.tensor(c["target_ignore_class"], dtype=torch.long)
    weight, s, ic = t(c["weight"]), c["label_smoothing"], c["ignore_class"]
    variants = {
        "cross_entropy": lambda x, r: F.cross_entropy(x, target, reduction=r),
        "cross_entropy_weighted_smoothed":
            lambda x, r: F.cross_entropy(x, target, weight=weight, reduction=r, label_smoothing=s),
        "cross_entropy_weighted_smoothed_ignore_class":
            lambda x, r: F.cross_entropy(x, target_ic, weight=weight, reduction=r, label_smoothing=s,
                                         ignore_index=ic),
        "nll_loss": lambda x, r: F.nll_loss(x, target, reduction=r),
        "nll_loss_weighted": lambda x, r: F.nll_loss(x, target, weight=weight, reduction=r),
        "nll_loss_weighted_ignore_class":
            lambda x, r: F.nll_loss(x, target_ic, weight=weight, reduction=r, ignore_index=ic),
    }
    out["results"] = {}
    for name, fn in variants.items():
        out["results"][name] = {}
        for r in REDUCTIONS:
            x = t(c["logits"], True)
            loss = fn(x, r)
            (gx,) = _grads(loss, t(c["upstream"]) if r == "none" else None, x)
            out["results"][name][r] = {"loss": L(loss), "grad_input": gx}
    return out


def inputs_optim_groups_schedulers(g):
    return {"objective": "sum(A*p*p) + sum(C*p) + sum(B*q*q) + sum(D*q)",
            "p0": L(torch.randn(3, 4, generator=g)), "q0": L(torch.randn(1, 4, generator=g)),
            "A": L(0.5 + torch.rand(3, 4, generator=g)), "C": L(torch.randn(3, 4, generator=g)),
            "B": L(0.5 + torch.rand(1, 4, generator=g)), "D": L(torch.randn(1, 4, generator=g)),
            "steps": 12,
            "runs": {
                "adamw": {"optimizer": "adamw", "defaults": {"lr": 0.05}, "groups": [{}]},
                "adamw_amsgrad": {"optimizer": "adamw",
                                  "defaults": {"lr": 0.1, "weight_decay": 0.1, "amsgrad": True}, "groups": [{}]},
                "adamw_groups_lambdalr": {"optimizer": "adamw", "defaults": {"lr": 0.05},
                                          "groups": [{}, {"weight_decay": 0.5, "betas": [0.8, 0.99]}],
                                          "scheduler": {"kind": "lambda", "lambda": "1 / (1 + 0.5 e)"}},
                "adam_groups_steplr": {"optimizer": "adam", "defaults": {"lr": 0.02},
                                       "groups": [{}, {"lr": 0.1, "weight_decay": 0.1}],
                                       "scheduler": {"kind": "step", "step_size": 3, "gamma": 0.5}},
                "sgd_groups_cosine": {"optimizer": "sgd", "defaults": {"lr": 0.1, "momentum": 0.9},
                                      "groups": [{}, {"momentum": 0.5, "nesterov": True}],
                                      "scheduler": {"kind": "cosine", "T_max": 4, "eta_min": 0.01}},
                "rmsprop_groups_cosine": {"optimizer": "rmsprop", "defaults": {"lr": 0.01},
                                          "groups": [{"centered": True}, {"lr": 0.03, "momentum": 0.3}],
                                          "scheduler": {"kind": "cosine", "T_max": 5, "eta_min": 0.0}},
            }}


SCHEDULER_LAMBDAS = {"1 / (1 + 0.5 e)": lambda e: 1.0 / (1.0 + 0.5 * e)}


def case_optim_groups_schedulers(c):
    # Each run: parameters p (from p0) and q (from q0); with one group [p, q],
    # with two groups [p] then [q] (the second group's options over the
    # run's defaults); the optional scheduler stepped after each
    # optimizer.step(). Per step: p and q after it, and every group's lr
    # after the scheduler's step (lrs_after_each_step; with no scheduler the
    # defaults' lr).
    out = copy.deepcopy(c)
    if c["objective"] != "sum(A*p*p) + sum(C*p) + sum(B*q*q) + sum(D*q)":
        raise KeyError("optim_groups_schedulers: objective " + c["objective"])
    A, C, B, D = t(c["A"]), t(c["C"]), t(c["B"]), t(c["D"])
    kinds = {"adam": torch.optim.Adam, "adamw": torch.optim.AdamW, "sgd": torch.optim.SGD,
             "rmsprop": torch.optim.RMSprop}
    for name, run in c["runs"].items():
        p, q = t(c["p0"], True), t(c["q0"], True)
        groups = run["groups"]
        if len(groups) == 1:
            param_groups = [dict(params=[p, q], **groups[0])]
        else:
            param_groups = [dict(params=[p], **groups[0]), dict(params=[q], **groups[1])]
        opt = kinds[run["optimizer"]](param_groups, **run["defaults"])
        sched = None
        spec = run.get("scheduler")
        if spec is not None:
            S = torch.optim.lr_scheduler
            if spec["kind"] == "step":
                sched = S.StepLR(opt, step_size=spec["step_size"], gamma=spec["gamma"])
            elif spec["kind"] == "cosine":
                sched = S.CosineAnnealingLR(opt, T_max=spec["T_max"], eta_min=spec["eta_min"])
            elif spec["kind"] == "lambda":
                sched = S.LambdaLR(opt, SCHEDULER_LAMBDAS[spec["lambda"]])
            else:
                raise KeyError("optim_groups_schedulers: scheduler " + spec["kind"])
        ps, qs, lrs = [], [], []
        for _ in range(c["steps"]):
            opt.zero_grad()
            ((A * p * p).sum() + (C * p).sum() + (B * q * q).sum() + (D * q).sum()).backward()
            opt.step()
            if sched is not None:
                sched.step()
            ps.append(L(p))
            qs.append(L(q))
            lrs.append([g["lr"] for g in opt.param_groups])
        out["runs"][name].update(p_after_each_step=ps, q_after_each_step=qs, lrs_after_each_step=lrs)
    return out


def inputs_schedulers_long(g):
    return {"base_lrs": [0.1, 0.02], "epochs": 30,
            "runs": {"step": {"kind": "step", "step_size": 4, "gamma": 0.3},
                     "cosine": {"kind": "cosine", "T_max": 7, "eta_min": 0.001},
                     "lambda": {"kind": "lambda", "lambda": "1 / (1 + 0.5 e)"}}}


def case_schedulers_long(c):
    # The learning rates of two SGD groups (base_lrs) after each of `epochs`
    # scheduler steps, without optimizer steps (the rates do not depend on
    # them): lrs[k] after step k + 1; lr_at_construction after the
    # constructor's own step.
    out = copy.deepcopy(c)
    S = torch.optim.lr_scheduler
    for name, spec in c["runs"].items():
        opt = torch.optim.SGD([{"params": [t([0.0], True)], "lr": lr} for lr in c["base_lrs"]], lr=1.0)
        if spec["kind"] == "step":
            sched = S.StepLR(opt, step_size=spec["step_size"], gamma=spec["gamma"])
        elif spec["kind"] == "cosine":
            sched = S.CosineAnnealingLR(opt, T_max=spec["T_max"], eta_min=spec["eta_min"])
        else:
            sched = S.LambdaLR(opt, SCHEDULER_LAMBDAS[spec["lambda"]])
        out["runs"][name]["lr_at_construction"] = [g["lr"] for g in opt.param_groups]
        lrs = []
        for _ in range(c["epochs"]):
            opt.step()
            sched.step()
            lrs.append([g["lr"] for g in opt.param_groups])
        out["runs"][name]["lrs"] = lrs
    return out


def inputs_layer_norm_embedding(g):
    return {"x": L(2 * torch.randn(4, 5, generator=g) + 1), "weight": L(0.5 + torch.rand(5, generator=g)),
            "bias": L(torch.randn(5, generator=g)), "eps": 1e-3, "upstream": L(torch.randn(4, 5, generator=g)),
            "table": L(torch.randn(6, 3, generator=g)), "indices": [4, 2, 0, 4, 5, 2, 1],
            "padding_idx": 2, "upstream_embedding": L(torch.randn(7, 3, generator=g))}


def case_layer_norm_embedding(c):
    # F.layer_norm over the last dimension (5), with weight and bias and
    # without, eps from the case; F.embedding of a table with and without
    # padding_idx. Gradients of sum(y * upstream).
    out = copy.deepcopy(c)
    r = {}
    for name, affine in (("layer_norm", True), ("layer_norm_no_affine", False)):
        x, w, b = t(c["x"], True), t(c["weight"], True), t(c["bias"], True)
        y = F.layer_norm(x, (x.shape[1],), w if affine else None, b if affine else None, eps=c["eps"])
        grads = _grads(y, t(c["upstream"]), x, w, b)
        r[name] = {"y": L(y), "grad_x": grads[0]}
        if affine:
            r[name].update(grad_weight=grads[1], grad_bias=grads[2])
    idx = torch.tensor(c["indices"], dtype=torch.long)
    for name, pad in (("embedding", None), ("embedding_padding", c["padding_idx"])):
        table = t(c["table"], True)
        y = F.embedding(idx, table, padding_idx=pad)
        (gt,) = _grads(y, t(c["upstream_embedding"]), table)
        r[name] = {"y": L(y), "grad_weight": gt}
    out["results"] = r
    return out


def inputs_binary_losses(g):
    n, k = 5, 3
    return {"probs": L(torch.sigmoid(2 * torch.randn(n, k, generator=g))),
            "logits": L(4 * torch.randn(n, k, generator=g)),
            "target": L(torch.rand(n, k, generator=g)),
            "weight": L(0.5 + torch.rand(1, k, generator=g)),
            "pos_weight": L(0.5 + 2 * torch.rand(1, k, generator=g)),
            "upstream": L(torch.randn(n, k, generator=g))}


def case_binary_losses(c):
    # binary_cross_entropy(probs, target) and
    # binary_cross_entropy_with_logits(logits, target), plain and with the
    # [1 x k] weight (and pos_weight for the logits form); soft targets in
    # [0, 1]. Per reduction: loss, grad_input, grad_target (of the loss, or of
    # sum(loss * upstream) for none).
    out = copy.deepcopy(c)
    w, pw = t(c["weight"]), t(c["pos_weight"])
    variants = {
        "binary_cross_entropy": ("probs", lambda x, y, r: F.binary_cross_entropy(x, y, reduction=r)),
        "binary_cross_entropy_weighted":
            ("probs", lambda x, y, r: F.binary_cross_entropy(x, y, weight=w, reduction=r)),
        "binary_cross_entropy_with_logits":
            ("logits", lambda x, y, r: F.binary_cross_entropy_with_logits(x, y, reduction=r)),
        "binary_cross_entropy_with_logits_weighted":
            ("logits", lambda x, y, r: F.binary_cross_entropy_with_logits(x, y, weight=w, pos_weight=pw,
                                                                           reduction=r)),
    }
    out["results"] = {}
    for name, (arg, fn) in variants.items():
        out["results"][name] = {}
        for r in REDUCTIONS:
            x, y = t(c[arg], True), t(c["target"], True)
            loss = fn(x, y, r)
            gx, gy = _grads(loss, t(c["upstream"]) if r == "none" else None, x, y)
            out["results"][name][r] = {"loss": L(loss), "grad_input": gx, "grad_target": gy}
    return out


def inputs_huber_loss(g):
    n, k = 4, 5
    return {"input": L(torch.randn(n, k, generator=g)), "target": L(torch.randn(n, k, generator=g)),
            "delta": 0.7, "upstream": L(torch.randn(n, k, generator=g))}


def case_huber_loss(c):
    # huber_loss(input, target, delta) per reduction: loss, grad_input,
    # grad_target (of the loss, or of sum(loss * upstream) for none).
    out = copy.deepcopy(c)
    out["results"] = {}
    for r in REDUCTIONS:
        x, y = t(c["input"], True), t(c["target"], True)
        loss = F.huber_loss(x, y, reduction=r, delta=c["delta"])
        gx, gy = _grads(loss, t(c["upstream"]) if r == "none" else None, x, y)
        out["results"][r] = {"loss": L(loss), "grad_input": gx, "grad_target": gy}
    return out


def inputs_reductions_comparisons(g):
    x = torch.randn(4, 5, generator=g)
    y = torch.where(torch.rand(4, 5, generator=g) < 0.3, x, torch.randn(4, 5, generator=g))
    return {"x": L(x), "y": L(y),
            "ties": L(torch.randint(0, 3, (3, 4), generator=g).to(F64)),
            "row": L(torch.randn(1, 5, generator=g)),
            "mask": L((torch.rand(4, 5, generator=g) > 0.5).to(F64)),
            "upstream": L(torch.randn(4, 5, generator=g)),
            "upstream_dim0": L(torch.randn(5, generator=g)), "upstream_dim1": L(torch.randn(4, generator=g))}


def case_reductions_comparisons(c):
    # argmax/argmin of x (flat, and along dims 0 and 1 with keepdim), max/min
    # of x and of ties (an integer-valued matrix with repeated values) with
    # the gradient of the value, and along each dim the values, indices and
    # the gradient of sum(values * upstream_dimD); the six comparisons of x
    # with y, with row (broadcast) and with 0; where(mask, x, row) with the
    # gradients of sum(result * upstream) for x and row.
    out = copy.deepcopy(c)
    x = t(c["x"])
    r = {}
    for fn in ("argmax", "argmin"):
        op = getattr(torch, fn)
        r[fn] = {"all": L(op(x)), "dim0": L(op(x, 0)), "dim1": L(op(x, 1)),
                 "dim0_keepdim": L(op(x, 0, keepdim=True)), "dim1_keepdim": L(op(x, 1, keepdim=True))}
        r[fn + "_ties"] = {"all": L(op(t(c["ties"]))), "dim0": L(op(t(c["ties"]), 0)),
                           "dim1": L(op(t(c["ties"]), 1))}
    for fn in ("max", "min"):
        op = getattr(torch, fn)
        for src in ("x", "ties"):
            a = t(c[src], True)
            v = op(a)
            v.backward()
            r[f"{fn}_{src}"] = {"value": L(v), "grad": L(a.grad)}
        for dim in (0, 1):
            a = t(c["x"], True)
            v, i = op(a, dim)
            (v * t(c[f"upstream_dim{dim}"])).sum().backward()
            r[f"{fn}_dim{dim}"] = {"values": L(v), "indices": L(i), "grad": L(a.grad)}
    y, row = t(c["y"]), t(c["row"])
    for fn in ("eq", "ne", "gt", "lt", "ge", "le"):
        op = getattr(torch, fn)
        r[fn] = {"y": L(op(x, y).to(F64)), "row": L(op(x, row).to(F64)), "zero": L(op(x, 0.0).to(F64))}
    a, b = t(c["x"], True), t(c["row"], True)
    w = torch.where(t(c["mask"]) != 0, a, b)
    (w * t(c["upstream"])).sum().backward()
    r["where"] = {"y": L(w), "grad_a": L(a.grad), "grad_b": L(b.grad)}
    out["results"] = r
    return out


def inputs_factories(g):
    # Arguments, not random numbers: ranges with fractional and negative
    # steps, a count that is not a whole number of steps, and linspaces of
    # odd and even lengths (the kernel counts down from `end` in the second half).
    return {"arange": [[0, 5, 1], [1, 2.5, 0.5], [-1, 1, 0.3], [3, -2, -0.7], [0, 0.9, 0.1]],
            "linspace": [[0, 1, 5], [-2, 3, 8], [1, -1, 7], [0.1, 0.7, 2], [2, 5, 1]]}


def case_factories(c):
    # torch.arange(start, end, step) and torch.linspace(start, end, steps) in
    # float64 for each argument list.
    out = copy.deepcopy(c)
    out["results"] = {"arange": [L(torch.arange(a, b, s, dtype=F64)) for a, b, s in c["arange"]],
                      "linspace": [L(torch.linspace(a, b, n, dtype=F64)) for a, b, n in c["linspace"]]}
    return out


def inputs_activations(g):
    return {"x": L(2 * torch.randn(3, 6, generator=g)),
            "x_positive": L(0.1 + 3 * torch.rand(3, 6, generator=g)),
            "x_wide": L(15 * torch.randn(3, 6, generator=g)),
            "upstream": L(torch.randn(3, 6, generator=g))}


ACTIVATIONS = {
    # name: (input, function)
    "sqrt": ("x_positive", torch.sqrt),
    "log1p": ("x_positive", torch.log1p),
    "expm1": ("x", torch.expm1),
    "sigmoid": ("x_wide", torch.sigmoid),
    "softplus": ("x_wide", F.softplus),
    "softplus_beta2_threshold5": ("x_wide", lambda x: F.softplus(x, beta=2, threshold=5)),
    "gelu": ("x", F.gelu),
    "gelu_tanh": ("x", lambda x: F.gelu(x, approximate="tanh")),
    "leaky_relu": ("x", F.leaky_relu),
    "leaky_relu_0.2": ("x", lambda x: F.leaky_relu(x, 0.2)),
    "elu": ("x", F.elu),
    "elu_alpha0.5": ("x", lambda x: F.elu(x, alpha=0.5)),
}


def case_activations(c):
    # Each function of ACTIVATIONS on its input: y and the gradient of
    # sum(y * upstream).
    out = copy.deepcopy(c)
    out["results"] = {}
    for name, (arg, fn) in ACTIVATIONS.items():
        x = t(c[arg], True)
        y = fn(x)
        (y * t(c["upstream"])).sum().backward()
        out["results"][name] = {"input": arg, "y": L(y), "grad_x": L(x.grad)}
    return out


# name -> (seed offset, input generator) of the cases --add-missing can create.
INPUTS = {
    "class_losses": (1, inputs_class_losses),
    "binary_losses": (2, inputs_binary_losses),
    "huber_loss": (3, inputs_huber_loss),
    "reductions_comparisons": (4, inputs_reductions_comparisons),
    "factories": (5, inputs_factories),
    "activations": (6, inputs_activations),
    "class_losses_ignore_index": (7, inputs_class_losses_ignore_index),
    "optim_groups_schedulers": (8, inputs_optim_groups_schedulers),
    "schedulers_long": (9, inputs_schedulers_long),
    "layer_norm_embedding": (10, inputs_layer_norm_embedding),
}


CASES = {
    "linear": case_linear,
    "elementwise": case_elementwise,
    "softmax": case_softmax,
    "categorical": case_categorical,
    "losses": case_losses,
    "lstm": case_lstm,
    "optim": case_optim,
    "reinforce_reference_loss": case_reinforce_reference_loss,
    "class_losses": case_class_losses,
    "binary_losses": case_binary_losses,
    "huber_loss": case_huber_loss,
    "reductions_comparisons": case_reductions_comparisons,
    "factories": case_factories,
    "activations": case_activations,
    "class_losses_ignore_index": case_class_losses_ignore_index,
    "optim_groups_schedulers": case_optim_groups_schedulers,
    "schedulers_long": case_schedulers_long,
    "layer_norm_embedding": case_layer_norm_embedding,
}


def worst(a, b, path="", acc=None):
    """(max |a - b| over every number of two same-shaped JSON values, where)."""
    if acc is None:
        acc = [0.0, ""]
    if isinstance(a, dict):
        if set(a) != set(b):
            raise ValueError(f"{path}: keys differ")
        for k in a:
            worst(a[k], b[k], f"{path}.{k}", acc)
    elif isinstance(a, list):
        if len(a) != len(b):
            raise ValueError(f"{path}: lengths {len(a)} vs {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            worst(x, y, f"{path}[{i}]", acc)
    elif isinstance(a, bool) or isinstance(a, str):
        if a != b:
            raise ValueError(f"{path}: {a!r} vs {b!r}")
    elif isinstance(a, (int, float)):
        d = abs(float(a) - float(b))
        if math.isnan(d) or d > acc[0]:
            acc[0], acc[1] = (math.inf if math.isnan(d) else d), path
    return acc


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--file", default=os.path.join(root, "test", "data", "reference", "torch_golden.json"))
    ap.add_argument("--tol", type=float, default=1e-12, help="largest absolute deviation accepted (1e-12)")
    ap.add_argument("--write", metavar="OUT", help="write the recomputed file to OUT")
    ap.add_argument("--add-missing", action="store_true",
                    help="add each case of INPUTS that the file lacks (inputs drawn from the file's seed plus the "
                         "case's offset, outputs computed) and rewrite --file with every other case untouched")
    args = ap.parse_args()
    try:
        with open(args.file) as f:
            golden = json.load(f)
    except (OSError, ValueError) as e:
        sys.stderr.write(f"regen-torch-golden: cannot read {args.file}: {e}\n")
        return 2
    if args.add_missing:
        added = [name for name in INPUTS if name not in golden["cases"]]
        for name in added:
            offset, make = INPUTS[name]
            gen = torch.Generator().manual_seed(golden["seed"] + offset)
            golden["cases"][name] = CASES[name](make(gen))
        try:
            with open(args.file, "w") as f:
                f.write(json.dumps(golden, indent=1))
        except OSError as e:
            sys.stderr.write(f"regen-torch-golden: cannot write {args.file}: {e}\n")
            return 4
        print("added " + (", ".join(added) if added else "nothing (every case is there)") + f" to {args.file}")
    unknown = set(golden["cases"]) - set(CASES)
    if unknown:
        sys.stderr.write("regen-torch-golden: no recipe for case(s) " + ", ".join(sorted(unknown)) + "\n")
        return 2

    print(f"torch {torch.__version__}, {args.file}, tolerance {args.tol:g}")
    regen = {"about": f"Golden values computed by PyTorch {torch.__version__} in float64; "
                      "see each case for its objective.",
             "seed": golden["seed"], "cases": {}}
    failed = []
    overall = 0.0
    for name, case in golden["cases"].items():
        new = CASES[name](case)
        regen["cases"][name] = new
        try:
            d, where = worst(case, new, name)
        except ValueError as e:  # e.g. a new case whose outputs are not in the file yet
            failed.append(name)
            print(f"  {name:26s} MISMATCH in structure: {e}")
            continue
        overall = max(overall, d)
        ok = d <= args.tol
        if not ok:
            failed.append(name)
        print(f"  {name:26s} worst |deviation| {d:.3e}{'  at ' + where if d > 0 else ''}"
              f"{'' if ok else '  MISMATCH'}")
    print(f"worst deviation over all cases: {overall:.3e}")
    if args.write:
        try:
            with open(args.write, "w") as f:
                f.write(json.dumps(regen, indent=1))
        except OSError as e:
            sys.stderr.write(f"regen-torch-golden: cannot write {args.write}: {e}\n")
            return 4
        print(f"wrote {args.write}")
    if failed:
        print("MISMATCH in " + ", ".join(failed) + f" (tolerance {args.tol:g})")
        return 1
    print("reproduced: every case within the tolerance")
    return 0


if __name__ == "__main__":
    sys.exit(main())
