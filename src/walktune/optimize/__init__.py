"""Gradient refinement of the gains on the periodic gait.

- `sequence`: one stride's mode sequence, read off the simulated gait;
- `selection`: the gains to vary and their bounds (a study `space:` or `all`);
- `nlp`: the multiple-shooting NLP of the stride (CasADi, IPOPT);
- `verify`: the result simulated by the hybrid simulator, compared with the orbit;
- `refine`: the three together (what `walktune optimize` runs);
- `cycle`, `cycle_ipopt`, `cycle_refine`: the limit-cycle form (`--form cycle`): the stride as one node with
  the exact stride derivatives and a floquet_max bound, IPOPT on it in trust-region rounds, the same
  verification; `cycle_steps`: its two-node variant (`--nodes 2`, a node at each heel strike);
- `budget`: the whole command's --max-time as one deadline; `compile_time`:
  the measured time of compiling the flows, printed before a compile;
- `_sim`: the one adapter to the simulator's internals.
"""
from walktune.optimize.refine import Refinement, refine
from walktune.optimize.selection import GainSelection, load_selection
from walktune.optimize.sequence import StartGaitError, Stride, read_stride

__all__ = ["GainSelection", "Refinement", "StartGaitError", "Stride", "load_selection", "read_stride", "refine"]
