"""Three physics engines behind one small interface.

A backend advances a batch of robots by one control step (several physics substeps) at fixed
joint targets:

    step(qpos [nq], qvel [nv], ctrl [nu], variant []) -> (qpos, qvel, sensordata)

written for one robot and vmapped by the caller, exactly like any JAX function. `variant` picks
the robot's (friction, base mass) from a fixed `VariantPool`, so both engines simulate the same
randomised worlds. Sensor values are those MuJoCo computed at the start of the last substep
(mj_step's convention on both engines); actuator forces are the ones applied during it.

- `MjxBackend`: MuJoCo XLA, all in the JAX graph; the choice on a GPU. With `impl="warp"` the
  same class runs MuJoCo Warp (NVIDIA Warp kernels called from the JAX graph, `warp-lang` from
  the `warp` extra): built for many contacts on a GPU; on a CPU its kernels run too, slowly,
  which is what the agreement tests use.
- `MujocoBackend`: MuJoCo's C engine; a vmapped call arrives as one `jax.pure_callback` with the
  whole batch, which `mujoco.rollout` steps in parallel threads. The choice on a CPU.
"""

from __future__ import annotations

import copy
import dataclasses
import os
import threading
from typing import Protocol

import morphbench._quiet_mjx  # noqa: F401, I001  (first: silences mjx's Warp notice before brax or mjx load it)
import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import mjx, rollout

from morphbench.env.config import BACKENDS
from morphbench.errors import MorphbenchError

WARP_CONTACTS_PER_ROBOT = 128
_START_TIME_S = 1.0  # any positive time: MuJoCo C's silent reset on a blow-up sets it back to 0


@dataclasses.dataclass(frozen=True)
class VariantPool:
    """A fixed set of randomised worlds: ground friction and base mass for each variant."""

    friction: np.ndarray  # [P]
    base_mass_kg: np.ndarray  # [P]

    @classmethod
    def sample(cls, model: mujoco.MjModel, base_body: int, count: int,
               friction: tuple[float, float], mass_delta_kg: tuple[float, float], seed: int) -> "VariantPool":
        rng = np.random.default_rng(seed)
        return cls(
            friction=rng.uniform(*friction, count),
            base_mass_kg=model.body_mass[base_body] + rng.uniform(*mass_delta_kg, count),
        )

    @classmethod
    def nominal(cls, model: mujoco.MjModel, base_body: int, terrain_geom: int) -> "VariantPool":
        return cls(
            friction=np.array([model.geom_friction[terrain_geom, 0]]),
            base_mass_kg=np.array([model.body_mass[base_body]]),
        )

    def __len__(self) -> int:
        return len(self.friction)

    def apply(self, model: mujoco.MjModel, index: int, base_body: int, terrain_geom: int) -> mujoco.MjModel:
        variant = copy.copy(model)
        variant.geom_friction[terrain_geom, 0] = self.friction[index]
        variant.body_mass[base_body] = self.base_mass_kg[index]
        return variant


class PhysicsBackend(Protocol):
    name: str
    substeps: int

    def step(self, qpos: jax.Array, qvel: jax.Array, ctrl: jax.Array, variant: jax.Array):
        ...


def resolve_backend(backend: str) -> str:
    """'auto' means MJX when JAX sees a GPU, MuJoCo C otherwise."""
    if backend not in BACKENDS:
        raise MorphbenchError(f"Unknown backend {backend!r}; choose one of {', '.join(BACKENDS)}.")
    if backend == "auto":
        return "mjx" if any(d.platform == "gpu" for d in jax.devices()) else "mujoco"
    return backend


class MjxBackend:
    """MJX; `impl` picks its engine: "jax" (MJX's own, backend "mjx") or "warp" (MuJoCo Warp)."""

    def __init__(self, model: mujoco.MjModel, pool: VariantPool, substeps: int,
                 base_body: int, terrain_geom: int, impl: str = "jax", robots: int | None = None):
        self.substeps = substeps
        self.name = "mjx" if impl == "jax" else "warp"
        if impl == "warp":
            _check_warp()
            if robots is None:
                raise MorphbenchError("The warp backend sizes its contact buffer for a number of robots: pass robots=N.")
            # Warp keeps the contacts of every robot in one buffer: robots past its end lose theirs
            # (Warp warns). 128 per robot is MuJoCo Warp's own per-world default for this model
            # with a height field (48 on a plane).
            self._data = mjx.make_data(model, impl="warp", naconmax=robots * WARP_CONTACTS_PER_ROBOT)
            self._model = mjx.put_model(model, impl="warp")
            # Warp prints a line whenever the solver or its line search stops at the model's
            # iteration limit, where MuJoCo C stops silently at the same limit (docs/model.md: the
            # solver's is converged). Its other warnings stay on, a contact-buffer overflow among them.
            from mujoco.mjx.warp import mujoco_warp

            overflow = mujoco_warp.OverflowType
            quiet = self._model.opt._impl.warn_overflow & ~int(overflow.ITERATIONS | overflow.LS_ITERATIONS)
            self._model = self._model.tree_replace({"opt._impl.warn_overflow": quiet})
        else:
            # Named, not left to MJX: where Warp is installed MJX may otherwise pick it on a GPU.
            self._model = mjx.put_model(model, impl="jax")
            self._data = mjx.make_data(self._model)
        friction = np.repeat(np.asarray(model.geom_friction)[None], len(pool), axis=0)
        friction[:, terrain_geom, 0] = pool.friction
        mass = np.repeat(np.asarray(model.body_mass)[None], len(pool), axis=0)
        mass[:, base_body] = pool.base_mass_kg
        self._friction = jnp.asarray(friction, jnp.float32)
        self._mass = jnp.asarray(mass, jnp.float32)

    def step(self, qpos, qvel, ctrl, variant):
        # Only the two randomised fields become per-robot under vmap; the height field stays shared.
        model = self._model.tree_replace(
            {"geom_friction": self._friction[variant], "body_mass": self._mass[variant]}
        )
        data = self._data.replace(qpos=qpos, qvel=qvel, ctrl=ctrl)
        data = jax.lax.fori_loop(0, self.substeps, lambda _, d: mjx.step(model, d), data)
        return data.qpos, data.qvel, data.sensordata


class MujocoBackend:
    name = "mujoco"

    def __init__(self, model: mujoco.MjModel, pool: VariantPool, substeps: int,
                 base_body: int, terrain_geom: int, threads: int | None = None):
        self.substeps = substeps
        self.threads = threads or os.cpu_count() or 1
        self._model = model
        self._variants = [pool.apply(model, i, base_body, terrain_geom) for i in range(len(pool))]
        self._datas = [mujoco.MjData(model) for _ in range(self.threads)]
        self._runner = rollout.Rollout(nthread=self.threads)
        self._lock = threading.Lock()  # one rollout at a time: the MjData scratch is shared
        self._state_size = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        # mjSTATE_FULLPHYSICS starts with time, then qpos, then qvel (MuJoCo's state order).
        self._qpos = slice(1, 1 + model.nq)
        self._qvel = slice(1 + model.nq, 1 + model.nq + model.nv)

    @property
    def model(self) -> mujoco.MjModel:
        return self._model

    def variant_models(self, variant: np.ndarray) -> list[mujoco.MjModel]:
        """The randomised model of each robot, by its variant index."""
        return [self._variants[i] for i in np.asarray(variant).reshape(-1)]

    def start_states(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        """mujoco.rollout's initial states [robots, state]: qpos and qvel only (no warm start), at
        a positive time, so that MuJoCo C's silent reset on a blow-up shows as time 0."""
        state = np.zeros((qpos.shape[0], self._state_size))
        state[:, self._qpos], state[:, self._qvel] = qpos, qvel
        state[:, 0] = _START_TIME_S
        return state

    def step(self, qpos, qvel, ctrl, variant):
        shapes = (
            jax.ShapeDtypeStruct(qpos.shape, jnp.float32),
            jax.ShapeDtypeStruct(qvel.shape, jnp.float32),
            jax.ShapeDtypeStruct(qpos.shape[:-1] + (self._model.nsensordata,), jnp.float32),
        )
        # broadcast_all: under vmap the callback sees the whole batch at once, so one call of
        # mujoco.rollout steps every robot in parallel threads.
        return jax.pure_callback(self.step_batch, shapes, qpos, qvel, ctrl, variant,
                                 vmap_method="broadcast_all")

    def step_batch(self, qpos, qvel, ctrl, variant):
        """The callback's body, numpy in and out: every robot's control step in one mujoco.rollout."""
        batch_shape = np.shape(qpos)[:-1]
        qpos = np.asarray(qpos, np.float64).reshape(-1, self._model.nq)
        qvel = np.asarray(qvel, np.float64).reshape(-1, self._model.nv)
        ctrl = np.asarray(ctrl, np.float64).reshape(-1, self._model.nu)
        variant = np.broadcast_to(np.asarray(variant), batch_shape).reshape(-1)
        count = qpos.shape[0]
        state = self.start_states(qpos, qvel)
        controls = np.repeat(ctrl[:, None, :], self.substeps, axis=1)
        models = self.variant_models(variant)
        states = np.empty((count, self.substeps, self._state_size))
        sensors = np.empty((count, self.substeps, self._model.nsensordata))
        with self._lock:
            self._runner.rollout(models, self._datas, state, controls, nstep=self.substeps,
                                 skip_checks=True, state=states, sensordata=sensors)
        last = states[:, -1]
        # On a blow-up MuJoCo C quietly resets the data (time back to 0, qpos to qpos0); report it
        # as the NaN it was, as MJX does, so the task ends that episode.
        reset_inside = last[:, 0] < _START_TIME_S
        last[reset_inside, self._qvel] = np.nan
        return (
            last[:, self._qpos].reshape(batch_shape + (self._model.nq,)).astype(np.float32),
            last[:, self._qvel].reshape(batch_shape + (self._model.nv,)).astype(np.float32),
            sensors[:, -1].reshape(batch_shape + (self._model.nsensordata,)).astype(np.float32),
        )

    def close(self) -> None:
        self._runner.close()


def _check_warp() -> None:
    try:
        import warp  # noqa: F401
    except ImportError as error:
        raise MorphbenchError(
            'The "warp" backend needs NVIDIA Warp: pip install -e ".[warp]" (warp-lang).'
        ) from error


def make_backend(name: str, model: mujoco.MjModel, pool: VariantPool, substeps: int,
                 base_body: int, terrain_geom: int, threads: int | None = None,
                 robots: int | None = None) -> PhysicsBackend:
    """threads: MuJoCo C's rollout threads; robots: the batch the warp backend is sized for."""
    name = resolve_backend(name)
    if name == "mjx":
        return MjxBackend(model, pool, substeps, base_body, terrain_geom)
    if name == "warp":
        return MjxBackend(model, pool, substeps, base_body, terrain_geom, impl="warp", robots=robots)
    return MujocoBackend(model, pool, substeps, base_body, terrain_geom, threads)
