"""Batched Waymax rollouts stepped from Rust.

:class:`BatchRollout` holds a batched state on the JAX device. Rust calls
:meth:`BatchRollout.reset` once and :meth:`BatchRollout.step` once per simulation step
with the SDC actions its policy chose; both return numpy arrays (the new step of the
simulated trajectory and Waymax's own metrics), so the Rust policy sees exactly
Waymax's state. The step is Waymax's ``MultiAgentEnvironment`` with the
``InvertibleBicycleModel`` and ``controlled_object=SDC`` (defaults: ``init_steps`` 11,
new objects allowed after warm-up); the other objects replay their log. When the SDC
itself replays its log (the expert-log driver), the step is the same environment
dynamics with no object controlled.

With ``sim_agents="idm"`` the other objects are driven by Waymax's own
``IDMRoutePolicy`` (its defaults and its own choice of objects) inside Waymax's
``PlanningAgentEnvironment``: the SDC takes the bicycle update of the Rust action, the
sim agent's trajectory updates are merged in for the objects it controls (all but the
SDC, less those that overlap another object at log step 0), and ``StateDynamics``
applies the merged update. When the SDC replays its log, the same merge is made
without the SDC's update, so the SDC follows its log. Metrics are Waymax's
``run_metrics`` for every object in both modes.

Reset and step are ``jax.vmap``-ed over the batch and compiled ahead of time, so
compilation is timed apart from stepping.
"""

import time

import jax
import jax.numpy as jnp
import numpy as np
from waymax import agents as waymax_agents
from waymax import config as waymax_config
from waymax import datatypes, dynamics
from waymax import env as waymax_env
from waymax import metrics as waymax_metrics
from waymax.env import planning_agent_environment

from py_eval.state import simulator_state

METRICS = ("log_divergence", "overlap", "offroad", "kinematic_infeasibility")
STEP_FIELDS = ("x", "y", "z", "vel_x", "vel_y", "yaw", "length", "width", "height", "valid")
# How the objects other than the SDC move.
SIM_AGENTS = ("log_replay", "idm")


def _controlled(state, idm):
    """The objects the sim agent ``idm`` controls in one episode ``[N]`` (none without
    one): what ``PlanningAgentEnvironment.step`` merges, the agent's own choice less
    the objects overlapping another object at log step 0."""
    if idm is None:
        return jnp.zeros_like(state.object_metadata.is_sdc)
    controllable = ~planning_agent_environment._initialized_overlap(state.log_trajectory)
    return idm.is_controlled_func(state) & controllable


def controlled_objects(arrays, sim_agents):
    """The objects the sim agents control ``[B, N]`` for the scenes of ``arrays``."""
    if sim_agents not in SIM_AGENTS:
        raise ValueError(f"unknown sim agents {sim_agents!r}; expected one of {list(SIM_AGENTS)}")
    idm = waymax_agents.IDMRoutePolicy() if sim_agents == "idm" else None
    state = simulator_state(arrays)
    return np.asarray(jax.vmap(lambda s: _controlled(s, idm))(state))


class _Program:
    """The environment and the compiled reset and step of one batch shape and metric set."""

    def __init__(self, state, metric_names, controls_sdc, sim_agents):
        self.metric_names = metric_names
        self.controls_sdc = controls_sdc
        self.sim_agents = sim_agents
        config = waymax_config.EnvironmentConfig(
            max_num_objects=state.log_trajectory.num_objects,
            controlled_object=waymax_config.ObjectType.SDC,
            metrics=waymax_config.MetricsConfig(metrics_to_run=metric_names),
        )
        if sim_agents == "idm":
            self.idm = waymax_agents.IDMRoutePolicy()
            self.env = waymax_env.PlanningAgentEnvironment(
                dynamics_model=dynamics.InvertibleBicycleModel(),
                config=config,
                sim_agent_actors=[self.idm],
                sim_agent_params=[{}],
            )
        else:
            self.idm = None
            self.env = waymax_env.MultiAgentEnvironment(
                dynamics_model=dynamics.InvertibleBicycleModel(), config=config)
        start = time.perf_counter()
        self.reset = jax.jit(jax.vmap(self._reset_one)).lower(state).compile()
        reset_state = self.reset(state)[0]
        actions = jnp.zeros((state.timestep.shape[0], 2), jnp.float32)
        self.step = jax.jit(jax.vmap(self._step_one)).lower(reset_state, actions).compile()
        self.compile_seconds = time.perf_counter() - start

    def _observe(self, state):
        current = datatypes.dynamic_slice(
            state.sim_trajectory, state.timestep, slice_size=1, axis=-1)
        fields = {f: getattr(current, f)[..., 0] for f in STEP_FIELDS}
        metrics = (waymax_metrics.run_metrics(state, self.env.config.metrics)
                   if self.metric_names else {})
        values = {f"{name}.value": m.value for name, m in metrics.items()}
        valid = {f"{name}.valid": m.valid for name, m in metrics.items()}
        return fields, {**values, **valid}

    def _reset_one(self, state):
        state = self.env.reset(state)
        return (state, *self._observe(state))

    def _step_one(self, state, sdc_action):
        if self.controls_sdc and self.idm is not None:
            # PlanningAgentEnvironment takes the SDC's action alone.
            state = self.env.step(
                state, datatypes.Action(data=sdc_action, valid=jnp.ones((1,), bool)))
        elif self.controls_sdc:
            is_sdc = state.object_metadata.is_sdc
            data = jnp.where(is_sdc[:, None], sdc_action[None, :], 0.0).astype(jnp.float32)
            action = datatypes.Action(data=data, valid=jnp.ones_like(is_sdc)[:, None])
            state = self.env.step(state, action)
        elif self.idm is not None:
            state = self._step_sim_agents_only(state)
        else:
            state = self._step_log_replay(state)
        return (state, *self._observe(state))

    def _step_log_replay(self, state):
        """The environment's dynamics with no object controlled: everything replays the log."""
        is_sdc = state.object_metadata.is_sdc
        action = datatypes.Action(
            data=jnp.zeros((is_sdc.shape[0], 2), jnp.float32),
            valid=jnp.zeros_like(is_sdc)[:, None])
        trajectory = self.env.dynamics.forward(
            action=action,
            trajectory=state.sim_trajectory,
            reference_trajectory=state.log_trajectory,
            is_controlled=jnp.zeros_like(is_sdc),
            timestep=state.timestep,
            allow_object_injection=self.env.config.allow_new_objects_after_warmup,
        )
        return state.replace(sim_trajectory=trajectory, timestep=state.timestep + 1)

    def _step_sim_agents_only(self, state):
        """``PlanningAgentEnvironment.step`` without the SDC's update: the sim agent's
        objects take its trajectory update, every other object (the SDC included)
        replays its log."""
        output = self.idm.select_action({}, state, None, None)
        trajectory = dynamics.StateDynamics().forward(
            action=output.action,
            trajectory=state.sim_trajectory,
            reference_trajectory=state.log_trajectory,
            is_controlled=_controlled(state, self.idm),
            timestep=state.timestep,
            allow_object_injection=self.env.config.allow_new_objects_after_warmup,
        )
        return state.replace(sim_trajectory=trajectory, timestep=state.timestep + 1)


# (array shapes, metric names, controls_sdc, sim_agents) -> _Program: one compilation each.
_PROGRAMS = {}


def _to_numpy(tree):
    return {k: np.asarray(v) for k, v in tree.items()}


class BatchRollout:
    """One batch of episodes, from reset to the end of the log."""

    def __init__(self, arrays, metrics, controls_sdc, sim_agents="log_replay"):
        unknown = sorted(set(metrics) - set(METRICS))
        if unknown:
            raise ValueError(f"unknown metrics {unknown}; Waymax metrics here are {list(METRICS)}")
        if sim_agents not in SIM_AGENTS:
            raise ValueError(f"unknown sim agents {sim_agents!r}; expected one of {list(SIM_AGENTS)}")
        self._initial = simulator_state(arrays)
        key = (tuple(sorted((k, v.shape) for k, v in arrays.items())), tuple(metrics),
               bool(controls_sdc), sim_agents)
        self.compile_seconds = 0.0
        if key not in _PROGRAMS:
            _PROGRAMS[key] = _Program(
                self._initial, tuple(metrics), bool(controls_sdc), sim_agents)
            self.compile_seconds = _PROGRAMS[key].compile_seconds
        self._program = _PROGRAMS[key]
        self._batch = self._initial.timestep.shape[0]
        self.state = None

    def reset(self):
        """Resets every episode; returns the whole simulated trajectory ``[B, N, T]`` per
        field (``trajectory.<field>``), the timestep ``[B]`` and the metrics ``[B, N]``."""
        state, _, metrics = self._program.reset(self._initial)
        self.state = state
        out = {f"trajectory.{f}": np.asarray(getattr(state.sim_trajectory, f)) for f in STEP_FIELDS}
        out["timestep"] = np.asarray(state.timestep)
        out.update(_to_numpy(metrics))
        return out

    def step(self, sdc_actions):
        """Advances every episode by one step with ``sdc_actions`` ``[B, 2]`` float32
        (acceleration, curvature; ignored when the SDC replays its log); returns the new
        step's fields ``[B, N]``, the timestep ``[B]`` and the metrics ``[B, N]``."""
        if self.state is None:
            raise RuntimeError("step before reset")
        sdc_actions = np.asarray(sdc_actions, dtype=np.float32)
        if sdc_actions.shape != (self._batch, 2):
            raise ValueError(
                f"sdc_actions: shape {sdc_actions.shape}, expected {(self._batch, 2)}")
        state, fields, metrics = self._program.step(self.state, sdc_actions)
        self.state = state
        out = _to_numpy(fields)
        out["timestep"] = np.asarray(state.timestep)
        out.update(_to_numpy(metrics))
        return out
