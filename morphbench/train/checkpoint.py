"""Checkpoints as plain .npz files: arrays only, loaded with allow_pickle=False, so loading one
can never run code. The tree structure comes from the code (a freshly initialised state), and
every stored array must match it by name, shape and dtype."""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from morphbench.errors import MorphbenchError
from morphbench.files import write_atomically


class _Mismatch(Exception):
    pass


def _named_leaves(tree: Any) -> tuple[list[tuple[str, Any]], Any]:
    leaves, treedef = jax.tree_util.tree_flatten_with_path(tree)
    return [(jax.tree_util.keystr(path), leaf) for path, leaf in leaves], treedef


def save(path: str | Path, tree: Any) -> None:
    named, _ = _named_leaves(tree)
    arrays = {name: np.asarray(leaf) for name, leaf in named}
    write_atomically(path, lambda tmp: np.savez(tmp, **arrays))


def load(path: str | Path, template: Any) -> Any:
    """Load a checkpoint into the structure of `template`; clear errors if missing or corrupt."""
    path = Path(path)
    if not path.is_file():
        raise MorphbenchError(f"No checkpoint at {str(path)!r}.")
    named, treedef = _named_leaves(template)
    try:
        with np.load(path, allow_pickle=False) as stored:
            leaves = []
            for name, leaf in named:
                if name not in stored.files:
                    raise _Mismatch(f"The checkpoint {str(path)!r} lacks {name}; it is from another recipe.")
                array = stored[name]
                expected = jnp.asarray(leaf)  # the dtype JAX gives it (float32 for Python floats)
                if array.shape != expected.shape or array.dtype != expected.dtype:
                    raise _Mismatch(
                        f"The checkpoint {str(path)!r} holds {name} as {array.dtype}{list(array.shape)}, "
                        f"expected {expected.dtype}{list(expected.shape)}; it is from another recipe."
                    )
                leaves.append(array)
    except _Mismatch as error:
        raise MorphbenchError(str(error)) from None
    except (zipfile.BadZipFile, ValueError, OSError, EOFError) as error:
        raise MorphbenchError(f"The checkpoint {str(path)!r} is corrupt ({error}).") from None
    return jax.tree_util.tree_unflatten(treedef, leaves)
