"""Proofs by property-directed reachability (IC3/PDR): z3's Spacer engine on Horn clauses.

The safety problem "no reachable step is bad" becomes three constrained Horn clauses over
one unknown relation `Inv` of the state:

    Inv(s)  <-  init(s) and domain(s)
    Inv(s') <-  Inv(s) and domain(s) and trans(s, i, s')
    false   <-  Inv(s) and bad(s, i)

Spacer (PDR generalised to SMT) either finds a derivation of `false` (a bad step is
reachable: the BMC engine then finds the shortest counterexample) or an inductive
invariant. That invariant is the proof *certificate*, and it is re-checked with a fresh
solver before anything is reported: it holds initially, it is preserved by `trans`
(together with the domains, so the certificate needs no assumption), and no step from it
is bad. `levels` is the number of PDR frames (the proof's depth).
"""

from __future__ import annotations

import os
import pickle
import select
import signal
import time
from dataclasses import dataclass

import z3
from pysmt.fnode import FNode

from bt_dsl.verify.symbolic.safety import Deadline
from bt_dsl.verify.symbolic.system import SymTS

#: seconds past the limit before Spacer's process is killed (its own timeout first)
KILL_GRACE_S = 0.5


@dataclass
class PdrOutcome:
    status: str  # "proved" | "reachable" | "unknown"
    levels: int | None = None
    reason: str = ""
    seconds: float = 0.0


def pdr(ts: SymTS, bad: FNode, deadline: Deadline, budget: float | None = None) -> PdrOutcome:
    """Run Spacer for at most `budget` seconds (and within `deadline`).

    Spacer does not always honour its own `timeout`, nor an interrupt of its context
    (a random mission kept it busy for minutes past a 5 s limit), so where the platform
    can fork it runs in a child process that is killed at the limit: a time limit is a
    time limit. The child re-checks the certificate itself and sends back the outcome."""
    t0 = time.monotonic()
    left = deadline.left()
    limit = budget if left is None else (left if budget is None else min(left, budget))
    if limit is not None and limit <= 0.05:
        return PdrOutcome("unknown", reason="time limit")
    if limit is None or not hasattr(os, "fork"):
        out = _spacer(ts, bad, limit)
    else:
        out = _in_child(lambda: _spacer(ts, bad, limit), limit + KILL_GRACE_S)
    out.seconds = time.monotonic() - t0
    return out


def _in_child(job, seconds: float) -> PdrOutcome:
    """`job()` in a forked child, its outcome pickled back through a pipe; killed after
    `seconds`."""
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: no return, no exit handlers, no flushing of the parent's buffers
        try:
            os.close(r)
            try:
                data = pickle.dumps(job())
            except BaseException as exc:  # noqa: BLE001 - reported to the parent as unknown
                data = pickle.dumps(PdrOutcome("unknown", reason=f"the PDR engine failed: {exc}"))
            with os.fdopen(w, "wb") as f:
                f.write(data)
        finally:
            os._exit(0)
    os.close(w)
    chunks: list[bytes] = []
    end = time.monotonic() + seconds
    try:
        while True:
            wait = end - time.monotonic()
            if wait <= 0 or not select.select([r], [], [], wait)[0]:
                os.kill(pid, signal.SIGKILL)
                return PdrOutcome("unknown", reason="time limit")
            chunk = os.read(r, 1 << 16)
            if not chunk:
                break
            chunks.append(chunk)
    finally:
        os.close(r)
        os.waitpid(pid, 0)
    try:
        return pickle.loads(b"".join(chunks))
    except Exception:  # noqa: BLE001 - a child that died (out of memory, a signal)
        return PdrOutcome("unknown", reason="the PDR engine's process ended without an answer")


def _spacer(ts: SymTS, bad: FNode, limit: float | None) -> PdrOutcome:
    helper = ts.env.factory.Solver(name="z3")  # its converter builds the z3 terms
    conv = helper.converter.convert
    cur = [conv(v) for v in ts.cur]
    nxt = [conv(v) for v in ts.nxt]
    inputs = [conv(v) for v in ts.inputs]
    init, trans, dom, bad_z = conv(ts.init), conv(ts.trans), conv(ts.domain), conv(bad)
    dom_next = z3.substitute(dom, *zip(cur, nxt)) if cur else dom
    inv = z3.Function("Inv", *[v.sort() for v in cur], z3.BoolSort())
    fp = z3.Fixedpoint(ctx=helper.z3.ctx)
    fp.set(engine="spacer")
    if limit is not None:
        fp.set("timeout", max(1, int(limit * 1000)))
    fp.register_relation(inv)
    for v in (*cur, *nxt, *inputs):
        fp.declare_var(v)
    fp.rule(inv(*cur), [init, dom])
    fp.rule(inv(*nxt), [inv(*cur), dom, trans])
    try:
        answer = fp.query(z3.And(inv(*cur), bad_z))
    except z3.Z3Exception:
        return PdrOutcome("unknown", reason="time limit")
    if answer == z3.sat:
        return PdrOutcome("reachable")
    if answer != z3.unsat:
        return PdrOutcome("unknown", reason=f"the PDR engine gave up ({fp.reason_unknown()})")
    cover = fp.get_cover_delta(-1, inv)
    levels = fp.get_num_levels(inv)
    cert = z3.substitute_vars(cover, *cur) if cur else cover
    cert_next = z3.substitute(cert, *zip(cur, nxt)) if cur else cert
    if not _valid(z3.Implies(z3.And(init, dom), z3.And(cert, dom))) \
            or not _valid(z3.Implies(z3.And(cert, dom, trans), z3.And(cert_next, dom_next))) \
            or not _valid(z3.Not(z3.And(cert, dom, bad_z))):
        return PdrOutcome("unknown", reason="internal: the PDR invariant did not re-check")  # pragma: no cover
    return PdrOutcome("proved", levels)


def _valid(f) -> bool:
    """Whether `f` holds for every assignment (a fresh solver finds no counterexample)."""
    s = z3.Solver(ctx=f.ctx)
    s.add(z3.Not(f))
    return s.check() == z3.unsat
