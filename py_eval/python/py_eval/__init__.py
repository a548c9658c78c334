"""The Python half of the orchestrator's Waymax backend.

The Rust crate `py_eval` embeds Python, passes each batch of converted scenarios as
numpy arrays (:mod:`py_eval.arrays`), and drives :class:`py_eval.rollout.BatchRollout`:
a batched Waymax simulator state (:mod:`py_eval.state`) stepped by jitted Waymax
environment functions, the SDC's actions coming from Rust each step. Importing this
package needs only numpy; the submodules ``state`` and ``rollout`` need jax and Waymax.
"""

__version__ = "0.1.0"
