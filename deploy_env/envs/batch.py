"""The deployment task shared by the single, the Gymnasium-vector and the SB3-vector env.

One :class:`DeploymentBatch` holds N deployments as arrays and steps them with one compiled
call, so the three environments give the same data bit for bit: the single environment is the
batch with N = 1.  Per-episode scenarios are drawn from each sub-environment's own
``np.random.Generator`` (seeded like Gymnasium's sub-environments: seed + i), through the
batch's scenario source (:mod:`deploy_env.envs.sources`).

The module's public names are ``__all__``: the batch, its parallel-kernel switch, the info
contract (``STEP_INFO_KEYS``, ``FINAL_INFO_KEYS``, ``SCENARIO_KEYS``) and, re-exported from
:mod:`deploy_env.envs.config`, ``make_config``, ``validate_options``, ``TaskConfig`` and
``RewardWeights``.  The batch's own public surface (what the environments, the evaluation loop,
the planner and the release option use) is the table of :class:`DeploymentBatch`
(``DeploymentBatch.SURFACE``; ``tests/test_layout.py`` checks that nothing outside this module
uses any other attribute of a batch).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from deploy_env import checks
from deploy_env.envs.buffers import cube, flat, pack, rows, views
from deploy_env.envs.config import (  # noqa: F401  (make_config, validate_options: re-exported)
    RANDOMIZE_DEFAULTS,
    RewardWeights,
    TaskConfig,
    make_config,
    public_scenario,
    validate_options,
)
from deploy_env.envs.observation import NOISE_ROWS, noise_std, observe_one
from deploy_env.envs.reward import FAILURES, NPREV, TASK, reward_and_end, task_constants
from deploy_env.envs.sources import check_source
from deploy_env.envs.streams import STREAM_RANDOMIZE, STREAM_SENSOR_NOISE
from deploy_env.layout import packed_layout
from deploy_env.physics.cache import NCACHE
from deploy_env.physics.constraints import FREE, LOCK, MODE_ENGAGED, NMODE
from deploy_env.physics.events import NO_ANGLE
from deploy_env.physics.integrator import (
    METRIC,
    NMET,
    advance,
    default_substep,
    new_metrics,
    resolve_contacts,
    set_transmission,
)
from deploy_env.physics.kinematics import euler_321
from deploy_env.physics.local import local_array, local_ints
from deploy_env.physics.params import AircraftParams
from deploy_env.physics.simulate import initial_state
from deploy_env.physics.state import NU, NX, SPEED, STATE
from deploy_env.physics.validity import (
    NVB,
    bounds_in_wind,
    launch_bounds,
    state_is_physical,
    wind_speed_bound,
)
from deploy_env.wind.distribution import build_wind, wind_width

__all__ = [
    "DeploymentBatch",
    "use_parallel_kernel",
    "STEP_INFO_KEYS",
    "FINAL_INFO_KEYS",
    "SCENARIO_KEYS",
    "make_config",
    "validate_options",
    "TaskConfig",
    "RewardWeights",
]

# the info contract: the keys of every step's info, of the end info and of its scenario
STEP_INFO_KEYS = ("time", "hinge_angle", "hinge_rate", "transmission_engaged", "locked", "roll_deg")
FINAL_INFO_KEYS = (
    "success",
    "failure",
    "t_B",
    "t_C",
    "I_B",
    "I_C",
    "transmission_impulse",
    "peak_roll_deg",
    "slip_time",
    "slip_energy",
    "completion_time",
    "release_deg",
    "scenario",
)
SCENARIO_KEYS = (
    "wind",
    "gust",
    "turbulence",
    "launch_speed",
    "air_density",
    "spring_preload",
    "stiffness",
)


# the kernel's output row of each deployment: the step's outcome, then the values of every
# step's info (STEP_INFO_KEYS), which the single env reads with the outcome in one call
OUT_ROWS = (
    ("REWARD", 1, "1", "the step's reward"),
    ("TERMINATED", 1, "flag", "1: the episode ended (success or failure)"),
    ("SUCCESS", 1, "flag", "1: both wings locked"),
    ("FAILURE", 1, "index", "-1 none, else the index in FAILURES"),
    ("TIME", 1, "s", "time since launch"),
    ("HINGE_ANGLE", 2, "rad", "q9, q10"),
    ("HINGE_RATE", 2, "rad/s", "u9, u10"),
    ("ENGAGED", 1, "flag", "1: the transmission engaged"),
    ("LOCKED", 2, "flag", "1: wing B, wing C locked"),
    ("ROLL", 1, "rad", "roll of the fuselage (3-2-1 Euler angles)"),
)
OUT, NOUT = packed_layout("OUT", OUT_ROWS)


def _step_info(t, q9, q10, u9, u10, engaged, lock_b, lock_c, roll) -> dict:
    """One step's info (keys ``STEP_INFO_KEYS``, in order; a literal on this hot path,
    checked against the declaration by tests/test_env.py) from its values as Python scalars
    (angles in rad); its arrays are its own."""
    return {
        "time": t,
        "hinge_angle": np.array((q9, q10)),
        "hinge_rate": np.array((u9, u10)),
        "transmission_engaged": engaged,
        "locked": np.array((lock_b, lock_c)),
        "roll_deg": math.degrees(roll),
    }


# ------------------------------------------------------------------------------ compiled parts
@njit(cache=True)
def _observe(e, X, MODE, T, P, W, K, steps, NOISE, O, CACHE):
    """Observation of deployment e into O[e]; the avionics set adds NOISE[e, step]."""
    k = min(steps[e], NOISE.shape[1] - 1)
    avionics = K[TASK.AVIONICS] > 0.5
    privileged = K[TASK.PRIVILEGED] > 0.5
    observe_one(
        X[e],
        MODE[e],
        T[e],
        P[e],
        W[e],
        K[TASK.DEADLINE],
        privileged,
        avionics,
        NOISE[e, k],
        O[e],
        CACHE[e],
    )


@njit(cache=True)
def _step_one(e, action, arrays, record_info):
    """One control interval of deployment e: transmission target, integration, the physical
    validity check (physics/validity.py, bounds ``VBND[e]``), observation, reward and end
    (:func:`~deploy_env.envs.reward.reward_and_end`).  ``out[e]`` = (reward, terminated,
    success, failure code), then with ``record_info`` the step info's values (``OUT``).
    ``arrays``: the batch's arrays (``DeploymentBatch.KERNEL_ARRAYS``)."""
    X, MODE, MET, T, P, W, DT, SCHED, K, prev, steps, NOISE, O, CACHE, VBND, out = arrays
    x = X[e]
    mode = MODE[e]
    met = MET[e]
    x0 = local_array(NX)  # the state before the step, on this function's stack (local.py)
    mode0 = local_ints(NMODE)
    met0 = local_array(NMET)
    x0[:] = x
    mode0[:] = mode
    met0[:] = met
    cache = CACHE[e]
    set_transmission(x, T[e], P[e], W[e], mode, met, action != 0, cache)
    T[e] = advance(x, mode, met, T[e], T[e] + K[TASK.DT], P[e], W[e], DT[e], SCHED[e], cache)
    steps[e] += 1
    diverged = state_is_physical(x, met, T[e], VBND[e], METRIC.I_B, METRIC.I_C) != 0
    if diverged:  # keep the last valid state: no NaN nor impossible value reaches obs or info
        x[:] = x0
        mode[:] = mode0
        met[:] = met0
    o = O[e]
    _observe(e, X, MODE, T, P, W, K, steps, NOISE, O, CACHE)
    r, success, failure = reward_and_end(x, mode, met, T[e], K, prev[e], o, diverged)
    out[e, OUT.REWARD] = r
    out[e, OUT.TERMINATED] = 1.0 if (success or failure >= 0) else 0.0
    out[e, OUT.SUCCESS] = 1.0 if success else 0.0
    out[e, OUT.FAILURE] = failure
    if record_info:
        _record_info(out[e], x, mode, T[e])


@njit(cache=True)
def _record_info(row, x, mode, t):
    """The step info's values into ``row`` (``OUT``'s info columns; the single env reads them
    with the outcome in one call, :meth:`DeploymentBatch.step_first`)."""
    row[OUT.TIME] = t
    row[OUT.HINGE_ANGLE] = x[STATE.Q9]
    row[OUT.HINGE_ANGLE + 1] = x[STATE.Q9 + 1]
    row[OUT.HINGE_RATE] = x[STATE.U + SPEED.U9]
    row[OUT.HINGE_RATE + 1] = x[STATE.U + SPEED.U9 + 1]
    row[OUT.ENGAGED] = 1.0 if mode[MODE_ENGAGED] != 0 else 0.0
    row[OUT.LOCKED] = 1.0 if mode[0] == LOCK else 0.0
    row[OUT.LOCKED + 1] = 1.0 if mode[1] == LOCK else 0.0
    row[OUT.ROLL] = euler_321(x)[0]


@njit(cache=True)
def _step_or_idle(e, actions, active, arrays, record_info):
    if active[e]:
        _step_one(e, actions[e], arrays, record_info)
        return
    # reset (or idle) since the last step: hand back its current observation
    X, MODE, MET, T, P, W, DT, SCHED, K, prev, steps, NOISE, O, CACHE, VBND, out = arrays
    _observe(e, X, MODE, T, P, W, K, steps, NOISE, O, CACHE)
    out[e, OUT.REWARD] = 0.0
    out[e, OUT.TERMINATED] = 0.0
    out[e, OUT.SUCCESS] = 0.0
    out[e, OUT.FAILURE] = -1.0
    if record_info:
        _record_info(out[e], X[e], MODE[e], T[e])


@njit(cache=True, inline="always")
def _kernel_arrays(F, I):
    """The kernel's arrays (``DeploymentBatch.KERNEL_ARRAYS``, in order) from its float64 and
    int64 buffers (:mod:`deploy_env.envs.buffers`)."""
    return (
        rows(F, I, 0),  # X
        rows(I, I, 1),  # MODE
        rows(F, I, 2),  # MET
        flat(F, I, 3),  # T
        rows(F, I, 4),  # P
        rows(F, I, 5),  # W
        flat(F, I, 6),  # DT
        rows(F, I, 7),  # SCHED
        flat(F, I, 8),  # K
        rows(F, I, 9),  # prev
        flat(I, I, 10),  # steps
        cube(F, I, 11),  # NOISE
        rows(F, I, 12),  # _obs
        rows(F, I, 13),  # CACHE
        rows(F, I, 14),  # VBND
        rows(F, I, 15),  # _out
    )


_MET0 = new_metrics()  # the metrics at an episode's start (read by _start_episode)
_MET0.flags.writeable = False


@njit(cache=True)
def _start_episode(i, fbuf, ibuf, x0, met0, launch, wind_speed, rigid):
    """Deployment i's episode start, once its parameters, wind and noise rows are written: the
    launch state ``x0``, wings free and the transmission disengaged, the metrics ``met0``, time,
    steps, the reward's memory and the assembly cache zero (new parameters and wind: nothing
    cached holds), the validity bounds of ``launch`` (``validity.launch_bounds``) in winds up to
    ``wind_speed`` (``validity.bounds_in_wind``), and then the fold-back stops made consistent."""
    X, MODE, MET, T, P, W, DT, SCHED, K, prev, steps, NOISE, O, CACHE, VBND, out = _kernel_arrays(
        fbuf, ibuf
    )
    X[i, :] = x0
    MODE[i, 0] = FREE
    MODE[i, 1] = FREE
    MODE[i, MODE_ENGAGED] = 0
    MET[i, :] = met0
    T[i] = 0.0
    steps[i] = 0
    prev[i, :] = 0.0
    CACHE[i, :] = 0.0
    bounds_in_wind(launch, wind_speed, VBND[i])
    resolve_contacts(X[i], 0.0, P[i], W[i], MODE[i], rigid, MET[i], CACHE[i])


@njit(cache=True)
def _step_serial(actions, active, fbuf, ibuf, record_info):
    arrays = _kernel_arrays(fbuf, ibuf)
    for e in range(arrays[0].shape[0]):
        _step_or_idle(e, actions, active, arrays, record_info)


@njit(cache=True, parallel=True)
def _step_parallel(actions, active, fbuf, ibuf, record_info):
    arrays = _kernel_arrays(fbuf, ibuf)
    for e in prange(arrays[0].shape[0]):
        _step_or_idle(e, actions, active, arrays, record_info)


@njit(cache=True)
def _observe_all(X, MODE, T, P, W, K, steps, NOISE, O, CACHE):
    for e in range(X.shape[0]):
        _observe(e, X, MODE, T, P, W, K, steps, NOISE, O, CACHE)


# ------------------------------------------------------------------------------ the batch
def use_parallel_kernel(parallel: bool) -> bool:
    """Check the ``parallel`` argument of a batch: numba's prange kernel over deployments.

    Off by default.  On 2 idle cores it steps N = 256 at 1.6-1.9x the serial rate
    (``scripts/bench_env.py``), and the data are the same bit for bit.  But its OpenMP worker
    threads compete with anything else on the cores: two training runs (torch in the same
    process) whose validation had once used it ran 5.3x slower (750 against 3,960 steps/s),
    one worker thread busy at about 50 % of a core throughout.  Opt in where the cores are free.
    """
    if isinstance(parallel, bool | np.bool_):
        return bool(parallel)
    raise ValueError(f"parallel must be True or False, got {parallel!r}")


class DeploymentBatch:
    """N deployments as arrays; ``step`` advances all active ones by one control interval.

    ``source``: where each episode's scenario comes from (:mod:`deploy_env.envs.sources`;
    None: the config's wind distribution).

    Public surface (``SURFACE``; every other attribute is the compiled kernel's and may change):

    ===========================================  ===============================================
    name                                         what
    ===========================================  ===============================================
    ``DeploymentBatch(config, n, parallel,       N deployments of the task ``config``
    source)``                                    (:class:`TaskConfig`, from ``make_config``)
    ``n``, ``config``, ``source``                their number, the task, the scenario source
    ``reset_one(i, rng, options)``               start deployment i's episode: its streams and
                                                 winds from the source (``rng``: the
                                                 sub-environment's generator), ``options``
                                                 checked by ``validate_options`` pinned on top
    ``step(actions, active)``                    one control interval of the active ones: (obs
                                                 (N, dim) float32, reward, terminated, success,
                                                 failure code), each (N,)
    ``step_first(actions, active)``              the same, deployment 0's entries as Python
                                                 scalars, and its step info (the single
                                                 environment)
    ``observe()``                                every deployment's observation (N, dim) float32
    ``step_info(i)``, ``reset_info(i)``          deployment i's info (``STEP_INFO_KEYS``; and
                                                 its ``scenario`` after a reset)
    ``final_info(i, success, failure_code)``     its end info (``FINAL_INFO_KEYS``); tells the
                                                 source the episode ended
    ``copy_slot(src, dst)``                      deployment(s) ``dst`` made exact copies of
                                                 ``src`` (planners branch from there)
    ``X``, ``MODE``, ``T``, ``steps``            read only: each deployment's state (N, 21),
                                                 modes (N, 3: wing B, wing C, engaged), time (s)
                                                 and control steps done
    ``scenarios``                                read only: each deployment's scenario
                                                 (``SCENARIO_KEYS``)
    ===========================================  ===============================================
    """

    SURFACE = (
        "n",
        "config",
        "source",
        "reset_one",
        "step",
        "step_first",
        "observe",
        "step_info",
        "reset_info",
        "final_info",
        "copy_slot",
        "X",
        "MODE",
        "T",
        "steps",
        "scenarios",
    )
    """The attributes of a batch that code outside this module may use (the table above)."""

    def __init__(self, config: TaskConfig, n: int, parallel: bool = False, source=None):
        n = checks.integer("num_envs", n, 1)
        self.config = config
        self.n = int(n)
        self.parallel = use_parallel_kernel(parallel)
        self.source = check_source(source)
        self.base_P = config.params.pack()
        nw = wind_width(config.deadline + 2 * config.control_dt, config.turbulence_dt)
        self.X = np.zeros((n, NX))
        self.MODE = np.zeros((n, 3), dtype=np.int64)
        self.MET = np.zeros((n, NMET))
        self.T = np.zeros(n)
        self.P = np.tile(self.base_P, (n, 1))
        self.W = np.zeros((n, nw))
        self.DT = np.full(n, default_substep(config.params))
        self.SCHED = np.full((n, 2), NO_ANGLE)
        self.steps = np.zeros(n, dtype=np.int64)
        self.prev = np.zeros((n, NPREV))  # what the reward remembers (reward.PREV_ROWS)
        # each deployment's assembly cache (physics/cache.py): M and f of its last state
        self.CACHE = np.zeros((n, NCACHE))
        # each deployment's physical validity bounds (physics/validity.py), set at reset
        self.VBND = np.zeros((n, NVB))
        self._out = np.zeros((n, NOUT))
        self.K = task_constants(config)
        self.scenarios: list[dict | None] = [None] * n
        self._obs = np.zeros((n, config.obs_dim), dtype=np.float64)
        # the avionics set's noise of every step of each episode (observation units), drawn at
        # reset from the episode's own stream STREAM_SENSOR_NOISE (a 1-step dummy otherwise)
        self.noisy = config.observation == "avionics" and config.sensor_noise > 0.0
        noise_steps = config.max_steps + 1 if self.noisy else 1
        self.NOISE = np.zeros((n, noise_steps, len(NOISE_ROWS)))
        self._noise_std = noise_std(config.control_dt, config.params.gamma0, config.sensor_noise)
        # the kernel's arrays become views of two buffers, which the kernel takes instead of
        # them (deploy_env/envs/buffers.py); written in place, never replaced
        fbuf, ibuf, arrays = pack([getattr(self, name) for name in self.KERNEL_ARRAYS])
        for name, view in zip(self.KERNEL_ARRAYS, arrays, strict=True):
            setattr(self, name, view)
        self._buffers = (fbuf, ibuf)
        self._launches: dict = {}  # (params, launch speed) -> (x0, launch bounds): _launch
        self._last_launch: tuple = (None, None, None)  # (params, launch speed, launch)
        self._base_DT = default_substep(config.params)
        self._base_quantities = {  # an episode's quantities unless drawn or given
            "launch_speed": config.launch_speed,
            "air_density": config.params.air_density,
            "spring_preload": config.params.spring_preload,
            "stiffness": config.params.wing_stiffness,
        }

    # ---- reset
    def reset_one(self, i: int, rng: np.random.Generator, options: dict) -> None:
        cfg = self.config
        # one draw from rng (each random part has its own child stream), the winds from the
        # source (by default the config's distribution: cfg.wind.sample(streams))
        streams, scen = self.source.episode(i, rng, cfg)
        if cfg.randomize or options:
            quantities, params = self._episode_params(streams, options)
            for name in ("wind", "gust", "turbulence"):
                if name in options:
                    scen[name] = options[name]
        else:  # the config's own quantities (most resets)
            quantities, params = self._base_quantities, cfg.params
        if params is cfg.params:
            self.P[i] = self.base_P
            self.DT[i] = self._base_DT
        else:
            self.P[i] = params.pack()
            self.DT[i] = default_substep(params)
        if self.noisy:
            noise = self.NOISE[i]
            streams.generator(STREAM_SENSOR_NOISE).standard_normal(out=noise)
            noise *= self._noise_std
        v0 = quantities["launch_speed"]
        W = self.W[i]
        build_wind(
            scen, streams, cfg.deadline + 2 * cfg.control_dt, cfg.turbulence_dt, max(v0, 1.0), W
        )
        x0, launch = self._launch(params, v0)
        fbuf, ibuf = self._buffers
        _start_episode(i, fbuf, ibuf, x0, _MET0, launch, wind_speed_bound(W), params.rigid)
        scen = dict(scen)
        scen.update(
            launch_speed=v0,
            air_density=quantities["air_density"],
            spring_preload=quantities["spring_preload"],
            stiffness="rigid" if math.isinf(quantities["stiffness"]) else quantities["stiffness"],
        )
        self.scenarios[i] = {k: scen[k] for k in SCENARIO_KEYS}

    def _episode_params(self, streams, options: dict) -> tuple[dict, AircraftParams]:
        """(quantities, parameters) of an episode that draws (``randomize``) or is given
        (``options``) its own launch speed, air density, spring preload or stiffness; the
        parameters are the config's own (the same object) unless one of them changed."""
        cfg = self.config
        quantities = dict(self._base_quantities)
        if cfg.randomize:
            extra = streams.generator(STREAM_RANDOMIZE).random(len(RANDOMIZE_DEFAULTS))
            for k, name in enumerate(RANDOMIZE_DEFAULTS):
                if name in cfg.randomize:
                    lo, hi = cfg.randomize[name]
                    quantities[name] = lo + (hi - lo) * float(extra[k])
        for name in quantities:
            if name in options:
                quantities[name] = options[name]
        params = cfg.params
        changes = {}
        if quantities["air_density"] != params.air_density:
            changes["air_density"] = quantities["air_density"]
        if quantities["spring_preload"] != params.spring_preload:
            changes["spring_preload"] = quantities["spring_preload"]
        if quantities["stiffness"] != params.wing_stiffness:
            changes["wing_stiffness"] = quantities["stiffness"]
        if changes:
            params = params.replace(**changes)
        return quantities, params

    LAUNCHES = 16
    """How many (parameters, launch speed) pairs a batch keeps the launch of (``_launch``)."""

    def _launch(self, params, launch_speed: float) -> tuple[np.ndarray, np.ndarray]:
        """(launch state, ``launch_bounds``) of ``params`` at ``launch_speed``: computed on
        the first reset with them and kept (read only), since they depend on nothing else; a
        batch whose episodes draw their parameters keeps the last ``LAUNCHES`` pairs."""
        if params is self._last_launch[0] and launch_speed == self._last_launch[1]:
            return self._last_launch[2]  # the pair of the last reset: no hash of params
        key = (params, launch_speed)
        launch = self._launches.get(key)
        if launch is None:
            x0 = initial_state(params, launch_speed)
            launch = (x0, launch_bounds(params, x0))
            for a in launch:
                a.flags.writeable = False
            if len(self._launches) >= self.LAUNCHES:
                self._launches.clear()
            self._launches[key] = launch
        self._last_launch = (params, launch_speed, launch)
        return launch

    KERNEL_ARRAYS = (
        "X",
        "MODE",
        "MET",
        "T",
        "P",
        "W",
        "DT",
        "SCHED",
        "K",
        "prev",
        "steps",
        "NOISE",
        "_obs",
        "CACHE",
        "VBND",
        "_out",
    )
    """The arrays the step kernel reads, in its order (``_kernel_arrays`` rebuilds them from the
    two buffers; ``_step_one`` unpacks the tuple)."""

    # ---- copy and pickle: the kernel's arrays are views of the two buffers, so a copy (or an
    # unpickled batch) rebuilds them from its own buffers rather than copying them apart
    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        for name in self.KERNEL_ARRAYS:
            del state[name]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        arrays = views(*self._buffers, len(self.KERNEL_ARRAYS))
        for name, view in zip(self.KERNEL_ARRAYS, arrays, strict=True):
            setattr(self, name, view)

    # ---- copy (planners: branch a deployment and try another action sequence from there)
    SLOT_ARRAYS = (
        "X",
        "MODE",
        "MET",
        "T",
        "P",
        "W",
        "DT",
        "SCHED",
        "steps",
        "prev",
        "NOISE",
        "CACHE",
        "VBND",
    )
    """Every per-deployment array: a deployment is these rows and its scenario, nothing else."""

    def copy_slot(self, src: int, dst) -> None:
        """Make deployment(s) ``dst`` (an index or an index array) exact copies of ``src``:
        stepped with the same actions they give the same data bit for bit."""
        for name in self.SLOT_ARRAYS:
            a = getattr(self, name)
            a[dst] = a[src]
        for d in np.atleast_1d(dst):
            self.scenarios[int(d)] = self.scenarios[src]

    # ---- step
    def step(self, actions: np.ndarray, active: np.ndarray):
        """Advance the active sub-environments one control interval (one compiled call).

        Returns (obs (N, dim) float32, reward (N,), terminated (N,), success (N,), failure
        code (N,): -1 none, else the index in FAILURES); inactive entries are 0/False/-1.
        """
        self._advance(actions, active, record_info=0)
        out = self._out
        return (
            self._obs.astype(np.float32),
            out[:, 0].copy(),
            out[:, 1] > 0.5,
            out[:, 2] > 0.5,
            out[:, 3].astype(np.int64),
        )

    def step_first(self, actions: np.ndarray, active: np.ndarray):
        """:meth:`step`, returning deployment 0's entries only, as Python scalars (the single
        environment's step): (obs (dim,) float32, reward, terminated, success, failure code,
        its :meth:`step_info`)."""
        self._advance(actions, active, record_info=1)
        r, terminated, success, failure, t, q9, q10, u9, u10, engaged, lock_b, lock_c, roll = (
            self._out[0].tolist()
        )
        info = _step_info(t, q9, q10, u9, u10, engaged > 0.5, lock_b > 0.5, lock_c > 0.5, roll)
        obs = self._obs[0].astype(np.float32)
        return obs, r, terminated > 0.5, success > 0.5, int(failure), info

    def _advance(self, actions: np.ndarray, active: np.ndarray, record_info: int) -> None:
        """The compiled step; ``record_info`` 1: also write the step info's values into the
        output rows (only the single env reads them; an int, which a compiled call takes
        faster than a bool)."""
        step = _step_parallel if self.parallel else _step_serial
        step(actions, active, *self._buffers, record_info)

    def observe(self) -> np.ndarray:
        _observe_all(
            self.X,
            self.MODE,
            self.T,
            self.P,
            self.W,
            self.K,
            self.steps,
            self.NOISE,
            self._obs,
            self.CACHE,
        )
        return self._obs.astype(np.float32)

    # ---- info
    def step_info(self, i: int) -> dict:
        """The info of every step (keys ``STEP_INFO_KEYS``), from deployment i's arrays."""
        x, mode = self.X[i], self.MODE[i]
        q9, q10 = x[STATE.Q9 : STATE.Q9 + 2].tolist()
        u9, u10 = x[STATE.U + SPEED.U9 : STATE.U + NU].tolist()
        engaged = bool(mode[MODE_ENGAGED] != 0)
        lock_b, lock_c = bool(mode[0] == LOCK), bool(mode[1] == LOCK)
        roll = euler_321(x)[0]
        return _step_info(float(self.T[i]), q9, q10, u9, u10, engaged, lock_b, lock_c, roll)

    def reset_info(self, i: int) -> dict:
        """The info of a freshly reset deployment i: its step info and its scenario."""
        return self.step_info(i) | {"scenario": public_scenario(self.scenarios[i])}

    def final_info(self, i: int, success: bool, failure_code: int) -> dict:
        """The end info of an episode (keys ``FINAL_INFO_KEYS``); the source is told the end."""
        self.source.episode_end(i, bool(success))
        met = self.MET[i]
        values = (
            bool(success),
            None if failure_code < 0 else FAILURES[failure_code],
            float(met[METRIC.T_B]),
            float(met[METRIC.T_C]),
            float(met[METRIC.I_B]),
            float(met[METRIC.I_C]),
            float(met[METRIC.TRANS_IMPULSE]),
            math.degrees(met[METRIC.PEAK_ROLL]),
            float(met[METRIC.SLIP_TIME]),
            float(met[METRIC.SLIP_ENERGY]),
            float(max(met[METRIC.T_B], met[METRIC.T_C])) if success else -1.0,
            math.degrees(met[METRIC.Q_RELEASE]) if met[METRIC.T_RELEASE] >= 0.0 else -1.0,
            public_scenario(self.scenarios[i]),
        )
        return dict(zip(FINAL_INFO_KEYS, values, strict=True))
