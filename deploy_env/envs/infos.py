"""Gymnasium's batched infos for several sub-environments in one pass.

A ``gymnasium.vector.VectorEnv`` batches the info dict of sub-environment i into the vector
info with ``VectorEnv._add_info(infos, info, i)``: every key becomes an array over the
sub-environments with a boolean mask ``_key`` beside it, nested dicts recursively, and
``final_obs`` an object array.  The vector env adds the final info of every episode that ends
and the scenario of every one that starts, and one call per sub-environment walks every key
and allocates a mask per key whether one exists or not: at N = 1024 (about 11 episodes
ending per step with random actions) the end infos took about 300 us of a step, about a sixth
of the vector env's Python.

:func:`add_infos` gives the infos of several sub-environments in one pass per key, with the
same result as calling ``VectorEnv._add_info`` for each in turn: the same keys in the same
order, the same array types (chosen by the first sub-environment's value, as Gymnasium
does), the same values and masks (``tests/test_infos.py`` compares the two on the
environment's own infos and on made-up ones).  Where the sub-environments' dicts do not have
the same keys, or a key holds a dict for one and not for another, and for a single
sub-environment (where the one-pass form gains nothing), it calls ``_add_info`` for each in
turn, which is Gymnasium's result by definition.  Measured on the env's end infos (medians of
30 interleaved rounds, quiet host): 11 sub-environments at N = 1024 281-330 -> 137-146 us,
3 at N = 256 84 -> 82 us, 1 the same.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

__all__ = ["add_infos"]

AddInfo = Callable[[dict, dict, int], dict]
"""``VectorEnv._add_info`` of the environment (bound): the one-at-a-time form."""


def _new_array(value, n: int) -> np.ndarray:
    """The array Gymnasium makes for a key whose first value is ``value``."""
    if type(value) in (int, float, bool) or issubclass(type(value), np.number):
        return np.zeros(n, dtype=type(value))
    if isinstance(value, np.ndarray):
        return np.zeros((n, *value.shape), dtype=value.dtype)
    return np.full(n, fill_value=None, dtype=object)


def add_infos(
    vector_infos: dict,
    env_infos: Sequence[dict],
    env_nums: Sequence[int],
    n: int,
    add_info: AddInfo,
) -> dict:
    """``vector_infos`` with ``env_infos[k]`` added for sub-environment ``env_nums[k]``, for
    every k in order, as ``add_info(vector_infos, env_infos[k], env_nums[k])`` would add them
    one by one; ``n`` is the number of sub-environments."""
    if not env_infos:
        return vector_infos
    first = env_infos[0]
    # final_obs is stored whole (an object array) whatever it is, as Gymnasium stores it
    nested = [(key, key != "final_obs" and isinstance(value, dict)) for key, value in first.items()]
    if len(env_infos) == 1 or not _alike(env_infos, nested):  # one: Gymnasium's is quicker
        for info, i in zip(env_infos, env_nums, strict=True):
            vector_infos = add_info(vector_infos, info, i)
        return vector_infos
    for key, is_dict in nested:
        values = [d[key] for d in env_infos]
        if is_dict:
            array = add_infos(vector_infos.get(key, {}), values, env_nums, n, add_info)
        else:
            if key in vector_infos:
                array = vector_infos[key]
            elif key == "final_obs":
                array = np.full(n, fill_value=None, dtype=object)
            else:
                array = _new_array(values[0], n)
            for i, value in zip(env_nums, values, strict=True):
                array[i] = value
        mask_key = "_" + key
        mask = vector_infos[mask_key] if mask_key in vector_infos else np.zeros(n, np.bool_)
        for i in env_nums:
            mask[i] = True
        vector_infos[key], vector_infos[mask_key] = array, mask
    return vector_infos


def _alike(env_infos: Sequence[dict], nested: list) -> bool:
    """Whether every info has the first's keys, each a dict where the first's is one."""
    keys = env_infos[0].keys()
    for d in env_infos[1:]:
        if d.keys() != keys:
            return False
        for key, is_dict in nested:
            if key != "final_obs" and isinstance(d[key], dict) != is_dict:
                return False
    return True
