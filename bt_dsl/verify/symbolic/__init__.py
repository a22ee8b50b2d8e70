"""The bundled checker's symbolic engines (pysmt + z3): BMC, k-induction, LTL.

Modules, bottom up:

- `values`: how values are terms -- integers with range constraints (`Encoding.INT`) or
  bit-vectors (`Encoding.BV`, the default; see benchmarks/RESULTS.md);
- `encode`: the mission as a symbolic transition system (`SymbolicMission`): state,
  init, one tick as `trans`, faults, deadlock, state predicates;
- `system`: the transition-system record the engines share and its unrolling;
- `safety`: incremental BMC and k-induction with lazily added simple-path constraints;
- `pdr`: proofs by IC3/PDR (z3's Spacer on Horn clauses), certificates re-checked;
- `ltl`: the linear bounded-LTL encoding (lasso counterexamples, fairness on the loop),
  the bad-prefix tableau of safety properties and liveness-to-safety, for proofs;
- `traces`: solver models to input traces, replayed in the interpreter;
- `check`: one property in, one `PropertyResult` out.

Entry points (all return `bt_dsl.verify.result.PropertyResult`):
`check_invariant(m, spec, bound, timeout)`, `check_ltl(m, spec, bound, timeout)`,
`check_range(m, bound, timeout)`, `check_deadlock(m, bound, timeout)`,
`check_fairness(m, ...)` (is there a fair run at all), `check_ctl(...)` (unsupported),
`check_spec(m, spec, ...)`, and
`verify_symbolic(m, only, bound, timeout) -> VerifyReport`.
"""

from bt_dsl.verify.symbolic.check import (
    DEFAULT_BOUND,
    DEFAULT_ENCODING,
    check_ctl,
    check_deadlock,
    check_fairness,
    check_invariant,
    check_ltl,
    check_range,
    check_spec,
    verify_symbolic,
)
from bt_dsl.verify.symbolic.encode import Observe, SymbolicMission, Unsupported, symbolic_mission
from bt_dsl.verify.symbolic.values import Encoding

__all__ = [
    "DEFAULT_BOUND", "DEFAULT_ENCODING", "check_ctl", "check_deadlock", "check_fairness", "check_invariant",
    "check_ltl", "check_range", "check_spec", "verify_symbolic", "Observe", "SymbolicMission",
    "Unsupported", "symbolic_mission", "Encoding",
]
