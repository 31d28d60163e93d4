"""The state of an :class:`adsmc.ADSMC` in one flat float64 array, declared once.

The compiled step (:mod:`adsmc.controllers.adsmc_kernel`) takes this array as its one
argument of state, so that a call passes little; the controller reads its attributes
(``beta``, ``gamma_hat``, ...) as views into it. The array holds the scalars
:data:`SCALARS`, then one block of nv values for each name in :data:`BLOCKS`: the gains,
the model's tangent layout (:meth:`adsmc.Dynamics.tangent_layout`), the observer state,
the values held from the previous call, and the last call's alpha, D_hat, s, sigma and
commanded acceleration. Offsets anywhere else are derived from these two tuples.

The compiled step freezes the offsets when it is compiled; it also compiles in a
fingerprint of this file, so that a change here compiles it anew (see
:mod:`adsmc.controllers.adsmc_kernel`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["BLOCKS", "SCALARS", "State", "block_start"]

SCALARS = ("n", "nq", "epsilon", "leakage", "gamma_max", "sign", "last_t", "started", "gamma")
BLOCKS = ("delta", "h", "K", "c", "boundary", "q_index", "kind", "beta", "y", "u", "alpha", "d_hat", "s", "sigma", "a_cmd")


_SCALAR = {name: i for i, name in enumerate(SCALARS)}
_BLOCK = {name: i for i, name in enumerate(BLOCKS)}


def block_start(name: str, n: int) -> int:
    """Index in the array of the first value of block ``name`` for nv = ``n``."""
    return len(SCALARS) + _BLOCK[name] * n


class State:
    """The array (``work``) for a robot of ``n`` velocities, with a view per block
    (``state.block("beta")``) and its scalars by name (``state["gamma"]``)."""

    def __init__(self, n: int, nq: int):
        self.__setstate__(np.zeros(len(SCALARS) + len(BLOCKS) * n))
        self["n"], self["nq"] = n, nq

    def __getstate__(self) -> np.ndarray:  # pickled as the array: the views are made again from it
        return self.work

    def __setstate__(self, work: np.ndarray) -> None:
        n = (len(work) - len(SCALARS)) // len(BLOCKS)
        self.work = work
        self._blocks = {name: work[block_start(name, n): block_start(name, n) + n] for name in BLOCKS}

    def block(self, name: str) -> np.ndarray:
        return self._blocks[name]

    def __getitem__(self, name: str) -> float:
        return float(self.work[_SCALAR[name]])

    def __setitem__(self, name: str, value: float) -> None:
        self.work[_SCALAR[name]] = value
