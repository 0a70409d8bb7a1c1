"""Checkpoints as plain .npz files: arrays only, loaded with allow_pickle=False, so loading one
can never run code. The tree structure comes from the code (a freshly initialised state), and
every stored array must match it by name, shape and dtype.

A training checkpoint holds the whole training state; a policy checkpoint (`save_policy`, what
`morphbench.shipped` ships) holds only what acting needs: the observation statistics and the
policy network, a fifth of the size. It can be evaluated, walked, played and exported, not trained on."""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from morphbench.errors import MorphbenchError
from morphbench.files import save_npz_atomically


class _Mismatch(Exception):
    pass


def _named_leaves(tree: Any) -> tuple[list[tuple[str, Any]], Any]:
    leaves, treedef = jax.tree_util.tree_flatten_with_path(tree)
    return [(jax.tree_util.keystr(path), leaf) for path, leaf in leaves], treedef


def save(path: str | Path, tree: Any, compressed: bool = False) -> None:
    named, _ = _named_leaves(tree)
    arrays = {name: np.asarray(leaf) for name, leaf in named}
    save_npz_atomically(path, arrays, compressed)


class PolicyCheckpoint(NamedTuple):
    """What acting needs of a training state; its member names never collide with TrainingState's."""

    normalizer_params: Any
    policy: Any


def save_policy(path: str | Path, state) -> None:
    """The training state's observation statistics and policy network, compressed."""
    save(path, PolicyCheckpoint(state.normalizer_params, state.params.policy), compressed=True)


def holds_policy_only(path: str | Path) -> bool:
    """Whether the checkpoint is a policy checkpoint (`save_policy`); False for a missing or
    unreadable file, which `load` then names."""
    try:
        with zipfile.ZipFile(path) as archive:
            return any(name.startswith(".policy") for name in archive.namelist())
    except (zipfile.BadZipFile, OSError):
        return False


def refuse_policy_only(path: str | Path) -> None:
    """Training needs the whole state: a policy checkpoint (a shipped policy) is one sentence."""
    if holds_policy_only(path):
        raise MorphbenchError(f"{str(path)!r} holds a policy only (no value network or optimiser state, as the "
                              f"shipped policies): it can be evaluated, walked, played and exported, not trained "
                              f"on or resumed.")


def load_acting_state(path: str | Path, template):
    """A training state to act with: the whole of a training checkpoint, or a policy checkpoint's
    statistics and policy with the rest (value network, optimiser) as in `template`."""
    if not holds_policy_only(path):
        return load(path, template)
    part = load(path, PolicyCheckpoint(template.normalizer_params, template.params.policy))
    return template._replace(normalizer_params=part.normalizer_params,
                             params=template.params.replace(policy=part.policy))


def load(path: str | Path, template: Any) -> Any:
    """Load a checkpoint into the structure of `template`; clear errors if missing or corrupt."""
    path = Path(path)
    if not path.is_file():
        raise MorphbenchError(f"No checkpoint at {str(path)!r}.")
    named, treedef = _named_leaves(template)
    try:
        with zipfile.ZipFile(path) as archive:
            members = set(archive.namelist())
            leaves = []
            for name, leaf in named:
                if f"{name}.npy" not in members:
                    raise _Mismatch(f"The checkpoint {str(path)!r} lacks {name}; it is from another recipe.")
                expected = jnp.asarray(leaf)  # the dtype JAX gives it (float32 for Python floats)
                with archive.open(f"{name}.npy") as handle:
                    leaves.append(_read_checked(handle, name, expected, path))
    except _Mismatch as error:
        raise MorphbenchError(str(error)) from None
    except (zipfile.BadZipFile, ValueError, OSError, EOFError, RuntimeError) as error:
        raise MorphbenchError(f"The checkpoint {str(path)!r} is corrupt ({error}).") from None
    return jax.tree_util.tree_unflatten(treedef, leaves)


def _read_checked(handle, name: str, expected: jax.Array, path: Path) -> np.ndarray:
    """One .npy member, its header checked against the template before any memory is allocated:
    a crafted header claiming a huge shape is refused, not allocated."""
    version = np.lib.format.read_magic(handle)
    if version == (1, 0):
        shape, fortran_order, dtype = np.lib.format.read_array_header_1_0(handle)
    elif version == (2, 0):
        shape, fortran_order, dtype = np.lib.format.read_array_header_2_0(handle)
    else:
        raise ValueError(f"unsupported .npy version {version}")
    if tuple(shape) != expected.shape or dtype != expected.dtype or fortran_order:
        raise _Mismatch(
            f"The checkpoint {str(path)!r} holds {name} as {dtype}{list(shape)}, "
            f"expected {expected.dtype}{list(expected.shape)}; it is from another recipe."
        )
    data = handle.read(expected.size * expected.dtype.itemsize)
    if len(data) != expected.size * expected.dtype.itemsize:
        raise ValueError(f"{name} is truncated")
    array = np.frombuffer(data, dtype=dtype).reshape(shape).copy()
    if np.issubdtype(array.dtype, np.floating) and not np.all(np.isfinite(array)):
        # A policy of NaN weights would act as zeros and be evaluated as if it had stood.
        raise _Mismatch(f"The checkpoint {str(path)!r} holds non-finite values in {name}: the training it comes "
                        f"from diverged, or the file was damaged; it is not used.")
    return array
