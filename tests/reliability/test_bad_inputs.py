"""Every bad input is refused with a typed error whose message names the argument or the problem.

Two tables. ``API_CASES``: a public function, a bad input, the expected error class (from
:mod:`aeroprim._errors`, or ``FileNotFoundError`` for a missing file) and a fragment of the message.
``CLI_CASES``: an ``aeroprim`` command line; the contract is exit code 2, nothing on stdout and exactly one
line on stderr, ``aeroprim: error: <ErrorClass>: <message>``, with no traceback. ``--debug`` re-raises.

=====================  ================================  ===========================================  ==================  ===============================
id                     entry point                       bad input                                    error               message fragment
=====================  ================================  ===========================================  ==================  ===============================
params-n-basis-0       primitives.DMPParams              n_basis=0                                    ValidationError     n_basis: expected an integer >= 1
params-n-basis-float   primitives.DMPParams              n_basis=2.5                                  ValidationError     n_basis: expected an integer
params-alpha-neg       primitives.DMPParams              alpha_z=-1                                   ValidationError     alpha_z: expected a number > 0
params-alpha-nan       primitives.DMPParams              alpha_z=nan                                  ValidationError     alpha_z: expected a finite
params-formulation     primitives.DMPParams              formulation="foo"                            UnknownNameError    formulation: expected one of
params-ratio           primitives.DMPParams              min_amplitude_ratio=2                        ValidationError     min_amplitude_ratio
fit-t-decreasing       primitives.fit_dmp                t reversed                                   ValidationError     t: expected strictly increasing
fit-t-duplicate        primitives.fit_dmp                t[0] == t[1]                                 ValidationError     t: expected strictly increasing
fit-t-2d               primitives.fit_dmp                t of shape (2, n)                            ShapeError          t: expected 1 dimension
fit-y-rows             primitives.fit_dmp                y with n-1 rows                              ShapeError          y: expected 101 rows
fit-y-3d               primitives.fit_dmp                y of shape (1, n, 2)                         ShapeError          y: expected 1 or 2 dimension
fit-y-nan              primitives.fit_dmp                NaN in y                                     ValidationError     y: expected finite values
fit-y-text             primitives.fit_dmp                y="abc"                                      ValidationError     y: expected an array of numbers
fit-too-few            primitives.fit_dmp                5 samples for 50 bases                       ValidationError     at least n_basis = 50 samples
fit-yd-shape           primitives.fit_dmp                yd of shape (3, 2)                           ShapeError          yd: expected shape (101, 2)
dmp-weights-cols       primitives.DMP                    weights (2, 5) for n_basis 10                ShapeError          weights: expected 10 columns
dmp-goal-shape         primitives.DMP                    goal of 3 values for 2 dims                  ShapeError          goal: expected shape (2,)
dmp-duration-0         primitives.DMP                    duration=0                                   ValidationError     duration: expected a number > 0
dmp-weights-inf        primitives.DMP                    infinite weights                             ValidationError     weights: expected finite values
dmp-names              primitives.DMP                    1 state name for 2 dims                      ShapeError          state_names: expected 2 names
rollout-dt-0           DMP.rollout                       dt=0                                         ValidationError     dt: expected a number > 0
rollout-dt-nan         DMP.rollout                       dt=nan                                       ValidationError     dt: expected a finite number
rollout-dt-tiny        DMP.rollout                       dt=1e-12 (10^12 steps)                       ValidationError     at most 10000000 are allowed
rollout-goal-shape     DMP.rollout                       goal of 3 values                             ShapeError          goals: expected shape
rollout-goal-nan       DMP.rollout                       NaN goal                                     ValidationError     goals: expected finite values
rollout-duration       DMP.rollout                       duration=-1                                  ValidationError     duration: expected a number > 0
rollout-t0             DMP.rollout                       t starting at 0.1                            ValidationError     t: expected times from the start
rollout-t-end          DMP.rollout                       t_end=-1                                     ValidationError     t_end: expected a number >= 0
batch-disagree         primitives.rollout_batch          3 goals, 4 starts                            ShapeError          n_rollouts disagree
batch-weights          primitives.rollout_batch          weights (3, 2, 7)                            ShapeError          weights: expected shape
combine-sum            primitives.combine_parallel       alpha summing to 1.1                         ValidationError     alpha: expected weights that sum
combine-negative       primitives.combine_parallel       alpha with -0.5                              ValidationError     alpha: expected every weight > 0
combine-nan            primitives.combine_parallel       alpha with NaN                               ValidationError     alpha: expected finite values
combine-length         primitives.combine_parallel       1 weight for 2 primitives                    ShapeError          alpha: expected 2 weights
combine-basis          primitives.combine_parallel       10 and 20 bases                              IncompatibleError   n_basis 20 != 10
combine-empty          primitives.combine_parallel       no primitives                                ShapeError          at least one primitive
combine-not-dmp        primitives.combine_parallel       a string among the primitives                ValidationError     dmps[1]: expected an aeroprim
combine-duration       primitives.combine_parallel       duration="longest"                           ValidationError     duration: expected seconds
load-dmp-missing       primitives.load_dmp               a path that does not exist                   FileNotFoundError   nope.npz
load-dmp-text          primitives.load_dmp               a text file named .npz                       DataError           not a readable aeroprim primitive
load-dmp-foreign       primitives.load_dmp               an NPZ without 'meta'                        DataError           no 'meta' entry
load-dmp-newer         primitives.load_dmp               format version 99                            DataError           is newer than this aeroprim
system-name            systems.get_system                "quadrotor"                                  UnknownNameError    name: expected one of 'uav2d'
unicycle-limits        systems.UnicycleParams            v_min > v_max                                ValidationError     v_min, v_max: expected v_min < v_max
unicycle-state         Unicycle2D.f                      state of 4 values                            ShapeError          x: expected shape (..., 3)
unicycle-input         Unicycle2D.f                      input of 3 values                            ShapeError          u: expected shape (..., 2)
unicycle-nan           Unicycle2D.f                      NaN state                                    ValidationError     x: expected finite values
simulate-method        systems.simulate                  method="euler"                               UnknownNameError    method: expected one of
simulate-t             systems.simulate                  decreasing t                                 ValidationError     t: expected strictly increasing
simulate-inputs        systems.simulate                  5 inputs for 100 steps                       ShapeError          inputs: expected shape (100, 2)
simulate-diverge       systems.simulate                  a policy that blows the state up             DivergenceError     became non-finite (at t =
simulate-policy-nan    systems.simulate                  a policy returning NaN                       ValidationError     policy(t, x): expected finite
reference-names        control.Reference.from_samples    1 name for 2 columns                         ShapeError          names: expected 2 distinct names
track-unknown-name     control.track                     reference of a state "z"                     ValidationError     got unknown ('z',)
track-dt               control.track                     dt=0                                         ValidationError     dt: expected a number > 0
track-dt-tiny          control.track                     dt=1e-9 (10^9 steps)                         ValidationError     at most 10000000 are allowed
track-not-reference    control.track                     a string as reference                        ValidationError     reference: expected a Reference
track-x0               control.track                     x0 of 2 values                               ShapeError          x0: expected shape (..., 3)
iol-gain               control.UnicycleIOLGains          kp1=0                                        ValidationError     kp1: expected a number > 0
heli-phi-max           control.HelicopterFLGains         phi_max=2 rad (> pi/2)                       ValidationError     phi_max: expected a number in
heli-cos-min           control.HelicopterFLGains         cos_min=0 (the singularity)                  ValidationError     cos_min: expected a number in
mpc-horizon            control.mpc.MPCSettings           horizon=0                                    ValidationError     horizon: expected an integer >= 1
mpc-dt                 control.mpc.MPCSettings           dt=-0.2                                      ValidationError     dt: expected a number > 0
mpc-v-limits           control.mpc.MPCSettings           v_limits=(0.6, -0.6)                         ValidationError     v_limits: expected (lower, upper)
mpc-q-negative         control.mpc.MPCSettings           q with -5                                    ValidationError     q: expected non-negative
mpc-integrator         control.mpc.MPCSettings           integrator="rk45"                            UnknownNameError    integrator: expected one of
mpc-all-zero           control.mpc.MPCSettings           every weight 0                               ValidationError     at least one positive weight
mpc-goal-bounds        control.mpc.stabilize             goal (5, 5, 0) outside |x| <= 2              ValidationError     goal: expected every state within
mpc-goal-shape         control.mpc.stabilize             goal of 2 values                             ShapeError          goal: expected shape (3,)
mpc-settings-type      control.mpc.stabilize             TrackingSettings for stabilization           ValidationError     settings: expected MPCSettings
mpc-infeasible         control.mpc.stabilize             terminal constraint, horizon 2               SolverError         Infeasible_Problem_Detected
mpc-track-shape        control.mpc.track_reference       states of 2 columns                          ShapeError          states: expected shape (101, 3)
mpc-dict-kind          control.mpc.settings_from_dict    kind="Foo"                                   UnknownNameError    kind: expected one of
mpc-dict-field         control.mpc.settings_from_dict    a misspelt field "horizonn"                  UnknownNameError    'horizonn'
io-missing             io.load_demonstration             a path that does not exist                   FileNotFoundError   nope.csv
io-nan-policy          io.load_demonstration             nan_policy="ignore"                          UnknownNameError    nan_policy: expected one of
io-fake-ulog           io.load_demonstration             a .ulg without the magic bytes               DataError           not a ULog file
io-csv-text            io.load_demonstration             "abc" in a number column                     DataError           column 'z', line 3
io-csv-empty           io.load_demonstration             an empty CSV                                 DataError           empty CSV file
io-csv-ragged          io.load_demonstration             a short CSV row                              DataError           line 3 has 1 field(s)
io-csv-column          io.load_demonstration             columns=["q"]                                UnknownNameError    columns: 'q'
io-csv-no-time         io.load_demonstration             no t/time column                             UnknownNameError    time_column: 't'
io-csv-nan             io.load_demonstration             NaN with nan_policy="refuse"                 DataError           nan_policy='refuse'
io-window-text         io.load_demonstration             window="5:a"                                 ValidationError     window: expected 'start:end'
io-window-empty        io.load_demonstration             a window with no samples                     DataError           holds 0 sample(s)
io-resample            io.load_demonstration             resample_hz=-1                               ValidationError     resample_hz: expected a number > 0
io-topic-csv           io.load_demonstration             topic= for a CSV                             ValidationError     topic: applies to ULog files only
io-instance-negative   io.load_demonstration             instance=-1                                  ValidationError     instance: expected an integer >= 0
io-instance-csv        io.load_demonstration             instance=1 for a CSV                         ValidationError     instance: applies to ULog files only
io-npz-no-y            io.load_demonstration             an NPZ without y                             DataError           missing array 'y'
io-npz-object          io.load_demonstration             an NPZ with an object array                  DataError           allow_pickle=False
io-npz-rows            io.load_demonstration             y with 50 rows for 101 times                 DataError           array 'y': expected shape
io-npz-field           io.load_demonstration             fields=["q"]                                 UnknownNameError    fields: 'q'
io-npz-text-y          io.load_demonstration             y of strings                                 DataError           expected numbers, got dtype
io-window-parse        io.parse_window                   "1:2:3"                                      ValidationError     window: expected 'start:end'
an-norm                analysis.matrix_measure           norm="fro"                                   ValidationError     norm: expected 1, 2 or inf
an-square              analysis.matrix_measure           a (2, 3) matrix                              ShapeError          expected square matrices
an-metric-nan          analysis.find_metric              a NaN Jacobian                               ValidationError     jacobians: expected finite
pi2-reuse              learning.PI2Settings              n_reuse == n_rollouts                        ValidationError     n_reuse: expected fewer
pi2-rollouts           learning.PI2Settings              n_rollouts=1                                 ValidationError     n_rollouts: expected an integer
pi2-h                  learning.PI2Settings              h=0                                          ValidationError     h: expected a number > 0
pi2-annealing          learning.PI2Settings              annealing="cosine"                           UnknownNameError    annealing: expected one of
pi2-seed               learning.learn                    rng=-3                                       ValidationError     rng: expected a non-negative seed
pi2-rng-type           learning.learn                    rng="seed"                                   ValidationError     rng: expected a numpy.random
pi2-dmp                learning.learn                    a string as the DMP                          ValidationError     dmp: expected a DMP
pi2-cost               learning.learn                    cost=42                                      ValidationError     cost: expected a cost object
pi2-cost-goal          learning.learn                    Eq47Cost goal of 3 values for 2 dims         ShapeError          goal: expected 2 values
pi2-cost-negative      learning.Eq47Cost                 q=-1                                         ValidationError     q: expected a number >= 0
lib-empty-name         library.Library.add               name=""                                      ValidationError     name: expected a non-empty
lib-duplicate          library.Library.add               the same name twice                          DuplicateNameError  exists already
lib-not-dmp            library.Library.add               a string as the DMP                          ValidationError     dmp: expected an aeroprim
lib-nan-metadata       library.Library.add               metadata {"x": nan}                          ValidationError     metadata['x']: expected finite
lib-not-found          library.Library.get               an unknown name                              NotFoundError       no primitive named 'zzz'
lib-corrupt            library.open_library              a file of garbage                            SchemaError         not an SQLite database
lib-foreign            library.open_library              another application's SQLite file            SchemaError         not an aeroprim library
lib-newer              library.open_library              user_version 99                              SchemaError         schema version 99 is newer
lib-import-foreign     library.import_primitive          an NPZ without 'record'                      DataError           no 'record' entry
lib-synth-empty        library.synthesize                a goal for an empty library                  NotFoundError       no 2-dimensional primitives
=====================  ================================  ===========================================  ==================  ===============================
"""  # noqa: E501 (the table of cases is wider than a code line)

from __future__ import annotations

import json
import sqlite3
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

import aeroprim.analysis as an
import aeroprim.control as ctl
import aeroprim.control.mpc as mpc
import aeroprim.io as aio
import aeroprim.learning as lrn
import aeroprim.library as lib
import aeroprim.primitives as prim
import aeroprim.systems as sys_
from aeroprim._errors import (
    AeroprimError,
    DataError,
    DivergenceError,
    DuplicateNameError,
    IncompatibleError,
    NotFoundError,
    SchemaError,
    ShapeError,
    SolverError,
    UnknownNameError,
    ValidationError,
)
from aeroprim.cli import app
from aeroprim.learning._pi2 import probabilities

T = np.linspace(0.0, 1.0, 101)
Y = np.stack([np.sin(T), T**2], axis=1)


@dataclass(frozen=True)
class Ctx:
    """What the cases need: a scratch folder with files, and small primitives."""

    tmp: Path
    dmp: prim.DMP
    dmp20: prim.DMP

    def write(self, name: str, text: str | bytes) -> Path:
        path = self.tmp / name
        path.write_bytes(text if isinstance(text, bytes) else text.encode())
        return path

    def npz(self, name: str, **arrays: Any) -> Path:
        path = self.tmp / name
        np.savez(path, **arrays)
        return path

    def library(self, name: str) -> lib.Library:
        return lib.open_library(self.tmp / name)


@pytest.fixture(scope="module")
def ctx(tmp_path_factory: pytest.TempPathFactory) -> Ctx:
    tmp = tmp_path_factory.mktemp("bad_inputs")
    dmp = prim.fit_dmp(T, Y, params=prim.DMPParams(n_basis=10)).dmp
    dmp20 = prim.fit_dmp(T, Y, params=prim.DMPParams(n_basis=20)).dmp
    return Ctx(tmp=tmp, dmp=dmp, dmp20=dmp20)


def _dmp(**kw: Any) -> prim.DMP:
    args: dict[str, Any] = {"weights": np.zeros((2, 10)), "start": np.zeros(2), "goal": np.ones(2), "duration": 1.0,
                            "params": prim.DMPParams(n_basis=10)}
    return prim.DMP(**{**args, **kw})


def _csv(c: Ctx, name: str, text: str, **kw: Any) -> Any:
    return aio.load_demonstration(c.write(name, text), **kw)


def _newer_dmp(c: Ctx) -> Any:
    meta, arrays = prim.dmp_to_record(c.dmp)
    return prim.load_dmp(c.npz("newer.npz", meta=np.str_(json.dumps({**meta, "version": 99})), **arrays))


def _twice(c: Ctx) -> None:
    with c.library("dup.sqlite") as store:
        store.add("a", c.dmp, system="uav2d")
        store.add("a", c.dmp, system="uav2d")


def _with_library(name: str, fn: Callable[[lib.Library], Any]) -> Callable[[Ctx], Any]:
    def run(c: Ctx) -> Any:
        with c.library(name) as store:
            return fn(store)

    return run


def _foreign_sqlite(c: Ctx) -> Any:
    path = c.tmp / "foreign.sqlite"
    with sqlite3.connect(path) as conn:
        conn.execute("CREATE TABLE IF NOT EXISTS x (a)")
    conn.close()
    return lib.open_library(path)


def _newer_library(c: Ctx) -> Any:
    path = c.tmp / "newer.sqlite"
    lib.open_library(path).close()
    conn = sqlite3.connect(path)
    conn.execute("PRAGMA user_version = 99")
    conn.commit()
    conn.close()
    return lib.open_library(path)


def _blow_up(t: float, x: np.ndarray) -> np.ndarray:
    return np.array([1e308, 0.0]) * (1.0 + np.abs(x[..., :2]).sum(axis=-1, keepdims=True))


UNI = sys_.Unicycle2D()
REF = ctl.Reference.from_samples(T, Y, names=("x", "y"))
IOL = ctl.UnicycleIOLinearization()
TINY = lrn.PI2Settings(n_updates=1, n_rollouts=3, n_reuse=1)

#: (id, call, expected error class, message fragment)
API_CASES: list[tuple[str, Callable[[Ctx], Any], type[Exception], str]] = [
    ("params-n-basis-0", lambda c: prim.DMPParams(n_basis=0), ValidationError, "n_basis: expected an integer >= 1"),
    ("params-n-basis-float", lambda c: prim.DMPParams(n_basis=2.5),  # type: ignore[arg-type]
     ValidationError, "n_basis: expected an integer"),
    ("params-alpha-neg", lambda c: prim.DMPParams(alpha_z=-1), ValidationError, "alpha_z: expected a number > 0"),
    ("params-alpha-nan", lambda c: prim.DMPParams(alpha_z=float("nan")), ValidationError, "alpha_z: expected a finite"),
    ("params-formulation", lambda c: prim.DMPParams(formulation="foo"),  # type: ignore[arg-type]
     UnknownNameError, "formulation: expected one of"),
    ("params-ratio", lambda c: prim.DMPParams(min_amplitude_ratio=2), ValidationError, "min_amplitude_ratio"),
    ("fit-t-decreasing", lambda c: prim.fit_dmp(T[::-1], Y), ValidationError, "t: expected strictly increasing"),
    ("fit-t-duplicate", lambda c: prim.fit_dmp(np.r_[0.0, T[:-1]], Y), ValidationError,
     "t: expected strictly increasing"),
    ("fit-t-2d", lambda c: prim.fit_dmp(np.stack([T, T]), Y), ShapeError, "t: expected 1 dimension"),
    ("fit-y-rows", lambda c: prim.fit_dmp(T, Y[:-1]), ShapeError, "y: expected 101 rows"),
    ("fit-y-3d", lambda c: prim.fit_dmp(T, Y[None]), ShapeError, "y: expected 1 or 2 dimension"),
    ("fit-y-nan", lambda c: prim.fit_dmp(T, np.where(T[:, None] > 0.5, np.nan, Y)), ValidationError,
     "y: expected finite values"),
    ("fit-y-text", lambda c: prim.fit_dmp(T, "abc"), ValidationError, "y: expected an array of numbers"),
    ("fit-too-few", lambda c: prim.fit_dmp(T[:5], Y[:5]), ValidationError, "at least n_basis = 50 samples"),
    ("fit-yd-shape", lambda c: prim.fit_dmp(T, Y, yd=np.zeros((3, 2))), ShapeError, "yd: expected shape (101, 2)"),
    ("dmp-weights-cols", lambda c: _dmp(weights=np.zeros((2, 5))), ShapeError, "weights: expected 10 columns"),
    ("dmp-goal-shape", lambda c: _dmp(goal=np.ones(3)), ShapeError, "goal: expected shape (2,)"),
    ("dmp-duration-0", lambda c: _dmp(duration=0.0), ValidationError, "duration: expected a number > 0"),
    ("dmp-weights-inf", lambda c: _dmp(weights=np.full((2, 10), np.inf)), ValidationError,
     "weights: expected finite values"),
    ("dmp-names", lambda c: _dmp(state_names=("a",)), ShapeError, "state_names: expected 2 names"),
    ("rollout-dt-0", lambda c: c.dmp.rollout(dt=0.0), ValidationError, "dt: expected a number > 0"),
    ("rollout-dt-nan", lambda c: c.dmp.rollout(dt=float("nan")), ValidationError, "dt: expected a finite number"),
    ("rollout-dt-tiny", lambda c: c.dmp.rollout(dt=1e-12), ValidationError, "at most 10000000 are allowed"),
    ("rollout-goal-shape", lambda c: c.dmp.rollout(goal=[1, 2, 3]), ShapeError, "goals: expected shape"),
    ("rollout-goal-nan", lambda c: c.dmp.rollout(goal=[np.nan, 1]), ValidationError, "goals: expected finite values"),
    ("rollout-duration", lambda c: c.dmp.rollout(duration=-1), ValidationError, "duration: expected a number > 0"),
    ("rollout-t0", lambda c: c.dmp.rollout(t=[0.1, 0.2]), ValidationError, "t: expected times from the start"),
    ("rollout-t-end", lambda c: c.dmp.rollout(t_end=-1.0), ValidationError, "t_end: expected a number >= 0"),
    ("batch-disagree", lambda c: prim.rollout_batch(c.dmp, goals=np.zeros((3, 2)), starts=np.zeros((4, 2))),
     ShapeError, "n_rollouts disagree"),
    ("batch-weights", lambda c: prim.rollout_batch(c.dmp, weights=np.zeros((3, 2, 7))), ShapeError,
     "weights: expected shape"),
    ("combine-sum", lambda c: prim.combine_parallel([c.dmp, c.dmp], [0.5, 0.6]), ValidationError,
     "alpha: expected weights that sum"),
    ("combine-negative", lambda c: prim.combine_parallel([c.dmp, c.dmp], [1.5, -0.5]), ValidationError,
     "alpha: expected every weight > 0"),
    ("combine-nan", lambda c: prim.combine_parallel([c.dmp, c.dmp], [np.nan, 0.5]), ValidationError,
     "alpha: expected finite values"),
    ("combine-length", lambda c: prim.combine_parallel([c.dmp, c.dmp], [1.0]), ShapeError, "alpha: expected 2 weights"),
    ("combine-basis", lambda c: prim.combine_parallel([c.dmp, c.dmp20], [0.5, 0.5]), IncompatibleError,
     "n_basis 20 != 10"),
    ("combine-empty", lambda c: prim.combine_parallel([], []), ShapeError, "at least one primitive"),
    ("combine-not-dmp", lambda c: prim.combine_parallel([c.dmp, "x"], [0.5, 0.5]),  # type: ignore[list-item]
     ValidationError, "dmps[1]: expected an aeroprim"),
    ("combine-duration", lambda c: prim.combine_parallel([c.dmp, c.dmp], [0.5, 0.5], duration="longest"),  # type: ignore[arg-type]
     ValidationError, "duration: expected seconds"),
    ("load-dmp-missing", lambda c: prim.load_dmp(c.tmp / "nope.npz"), FileNotFoundError, "nope.npz"),
    ("load-dmp-text", lambda c: prim.load_dmp(c.write("text.npz", "hello")), DataError,
     "not a readable aeroprim primitive"),
    ("load-dmp-foreign", lambda c: prim.load_dmp(c.npz("foreign.npz", t=T)), DataError, "no 'meta' entry"),
    ("load-dmp-newer", _newer_dmp, DataError, "is newer than this aeroprim"),
    ("system-name", lambda c: sys_.get_system("quadrotor"), UnknownNameError, "name: expected one of 'uav2d'"),
    ("unicycle-limits", lambda c: sys_.UnicycleParams(v_min=1, v_max=0), ValidationError,
     "v_min, v_max: expected v_min < v_max"),
    ("unicycle-state", lambda c: UNI.f(np.zeros(4), np.zeros(2)), ShapeError, "x: expected shape (..., 3)"),
    ("unicycle-input", lambda c: UNI.f(np.zeros(3), np.zeros(3)), ShapeError, "u: expected shape (..., 2)"),
    ("unicycle-nan", lambda c: UNI.f([np.nan, 0, 0], np.zeros(2)), ValidationError, "x: expected finite values"),
    ("simulate-method", lambda c: sys_.simulate(UNI, np.zeros(3), np.zeros(2), T, method="euler"), UnknownNameError,
     "method: expected one of"),
    ("simulate-t", lambda c: sys_.simulate(UNI, np.zeros(3), np.zeros(2), T[::-1]), ValidationError,
     "t: expected strictly increasing"),
    ("simulate-inputs", lambda c: sys_.simulate(UNI, np.zeros(3), np.zeros((5, 2)), T), ShapeError,
     "inputs: expected shape (100, 2)"),
    ("simulate-diverge", lambda c: sys_.simulate(UNI, np.zeros(3), _blow_up, T, saturate=False), DivergenceError,
     "became non-finite (at t ="),
    ("simulate-policy-nan", lambda c: sys_.simulate(UNI, np.zeros(3), lambda t, x: np.array([np.nan, 0.0]), T),
     ValidationError, "policy(t, x): expected finite"),
    ("reference-names", lambda c: ctl.Reference.from_samples(T, Y, names=("x",)), ShapeError,
     "names: expected 2 distinct names"),
    ("track-unknown-name", lambda c: ctl.track(UNI, IOL, ctl.Reference.from_samples(T, Y, names=("x", "z")),
                                               np.zeros(3)), ValidationError, "got unknown ('z',)"),
    ("track-dt", lambda c: ctl.track(UNI, IOL, REF, np.zeros(3), dt=0), ValidationError, "dt: expected a number > 0"),
    ("track-dt-tiny", lambda c: ctl.track(UNI, IOL, REF, np.zeros(3), dt=1e-9), ValidationError,
     "at most 10000000 are allowed"),
    ("track-not-reference", lambda c: ctl.track(UNI, IOL, "ref", np.zeros(3)),  # type: ignore[arg-type]
     ValidationError, "reference: expected a Reference"),
    ("track-x0", lambda c: ctl.track(UNI, IOL, REF, np.zeros(2)), ShapeError, "x0: expected shape (..., 3)"),
    ("iol-gain", lambda c: ctl.UnicycleIOLGains(kp1=0), ValidationError, "kp1: expected a number > 0"),
    ("heli-phi-max", lambda c: ctl.HelicopterFLGains(phi_max=2.0), ValidationError, "phi_max: expected a number in"),
    ("heli-cos-min", lambda c: ctl.HelicopterFLGains(cos_min=0.0), ValidationError, "cos_min: expected a number in"),
    ("mpc-horizon", lambda c: mpc.MPCSettings(horizon=0), ValidationError, "horizon: expected an integer >= 1"),
    ("mpc-dt", lambda c: mpc.MPCSettings(dt=-0.2), ValidationError, "dt: expected a number > 0"),
    ("mpc-v-limits", lambda c: mpc.MPCSettings(v_limits=(0.6, -0.6)), ValidationError,
     "v_limits: expected (lower, upper)"),
    ("mpc-q-negative", lambda c: mpc.MPCSettings(q=(1, -5, 0.1)), ValidationError, "q: expected non-negative"),
    ("mpc-integrator", lambda c: mpc.MPCSettings(integrator="rk45"), UnknownNameError, "integrator: expected one of"),
    ("mpc-all-zero", lambda c: mpc.MPCSettings(q=(0, 0, 0), r=(0, 0)), ValidationError,
     "at least one positive weight"),
    ("mpc-goal-bounds", lambda c: mpc.stabilize(goal=(5, 5, 0)), ValidationError, "goal: expected every state within"),
    ("mpc-goal-shape", lambda c: mpc.stabilize(goal=(1, 1)), ShapeError, "goal: expected shape (3,)"),
    ("mpc-settings-type", lambda c: mpc.stabilize(settings=mpc.TrackingSettings()),  # type: ignore[arg-type]
     ValidationError, "settings: expected MPCSettings"),
    ("mpc-infeasible", lambda c: mpc.stabilize(settings=mpc.MPCSettings(terminal_constraint=True, horizon=2,
                                                                        max_time=0.4)),
     SolverError, "Infeasible_Problem_Detected"),
    ("mpc-track-shape", lambda c: mpc.track_reference(T, np.zeros((101, 2))), ShapeError,
     "states: expected shape (101, 3)"),
    ("mpc-dict-kind", lambda c: mpc.settings_from_dict({"kind": "Foo"}), UnknownNameError, "kind: expected one of"),
    ("mpc-dict-field", lambda c: mpc.settings_from_dict({"kind": "MPCSettings", "horizonn": 3}), UnknownNameError,
     "'horizonn'"),
    ("io-missing", lambda c: aio.load_demonstration(c.tmp / "nope.csv"), FileNotFoundError, "nope.csv"),
    ("io-nan-policy", lambda c: _csv(c, "np.csv", "t,z\n0,1\n1,2\n2,3\n", nan_policy="ignore"), UnknownNameError,
     "nan_policy: expected one of"),
    ("io-fake-ulog", lambda c: aio.load_demonstration(c.write("fake.ulg", "notulog")), DataError, "not a ULog file"),
    ("io-csv-text", lambda c: _csv(c, "a.csv", "t,z\n0,1\n1,abc\n"), DataError, "column 'z', line 3"),
    ("io-csv-empty", lambda c: _csv(c, "e.csv", ""), DataError, "empty CSV file"),
    ("io-csv-ragged", lambda c: _csv(c, "r.csv", "t,z\n0,1\n1\n"), DataError, "line 3 has 1 field(s)"),
    ("io-csv-column", lambda c: _csv(c, "c.csv", "t,z\n0,1\n1,2\n2,3\n", columns=["q"]), UnknownNameError,
     "columns: 'q'"),
    ("io-csv-no-time", lambda c: _csv(c, "n.csv", "a,z\n0,1\n1,2\n2,3\n"), UnknownNameError, "time_column: 't'"),
    ("io-csv-nan", lambda c: _csv(c, "nan.csv", "t,z\n0,1\n1,nan\n2,3\n"), DataError, "nan_policy='refuse'"),
    ("io-window-text", lambda c: _csv(c, "w1.csv", "t,z\n0,1\n1,2\n2,3\n", window="5:a"), ValidationError,
     "window: expected 'start:end'"),
    ("io-window-empty", lambda c: _csv(c, "w2.csv", "t,z\n0,1\n1,2\n2,3\n", window="10:20"), DataError,
     "holds 0 sample(s)"),
    ("io-resample", lambda c: _csv(c, "w3.csv", "t,z\n0,1\n1,2\n2,3\n", resample_hz=-1), ValidationError,
     "resample_hz: expected a number > 0"),
    ("io-topic-csv", lambda c: _csv(c, "w4.csv", "t,z\n0,1\n1,2\n2,3\n", topic="x"), ValidationError,
     "topic: applies to ULog files only"),
    ("io-instance-negative", lambda c: _csv(c, "w5.csv", "t,z\n0,1\n1,2\n2,3\n", instance=-1), ValidationError,
     "instance: expected an integer >= 0"),
    ("io-instance-csv", lambda c: _csv(c, "w6.csv", "t,z\n0,1\n1,2\n2,3\n", instance=1), ValidationError,
     "instance: applies to ULog files only"),
    ("io-npz-no-y", lambda c: aio.load_demonstration(c.npz("noy.npz", t=T)), DataError, "missing array 'y'"),
    ("io-npz-object", lambda c: aio.load_demonstration(c.npz("obj.npz", t=T, y=np.array([None] * 101, dtype=object))),
     DataError, "allow_pickle=False"),
    ("io-npz-rows", lambda c: aio.load_demonstration(c.npz("rows.npz", t=T, y=np.zeros((50, 2)))), DataError,
     "array 'y': expected shape"),
    ("io-npz-field", lambda c: aio.load_demonstration(c.npz("fld.npz", t=T, y=Y), fields=["q"]), UnknownNameError,
     "fields: 'q'"),
    ("io-npz-text-y", lambda c: aio.load_demonstration(c.npz("ty.npz", t=T, y=np.array(["a"] * 101))), DataError,
     "expected numbers, got dtype"),
    ("io-window-parse", lambda c: aio.parse_window("1:2:3"), ValidationError, "window: expected 'start:end'"),
    ("an-norm", lambda c: an.matrix_measure(np.eye(2), norm="fro"), ValidationError,
     "norm: expected 1, 2 or inf"),
    ("an-square", lambda c: an.matrix_measure(np.zeros((2, 3))), ShapeError, "expected square matrices"),
    ("an-metric-nan", lambda c: an.find_metric(np.full((2, 2), np.nan)), ValidationError, "jacobians: expected finite"),
    ("pi2-reuse", lambda c: lrn.PI2Settings(n_reuse=10, n_rollouts=10), ValidationError, "n_reuse: expected fewer"),
    ("pi2-rollouts", lambda c: lrn.PI2Settings(n_rollouts=1), ValidationError, "n_rollouts: expected an integer"),
    ("pi2-h", lambda c: lrn.PI2Settings(h=0), ValidationError, "h: expected a number > 0"),
    ("pi2-annealing", lambda c: lrn.PI2Settings(annealing="cosine"), UnknownNameError, "annealing: expected one of"),
    ("pi2-seed", lambda c: lrn.learn(c.dmp, lrn.Eq47Cost(), TINY, rng=-3), ValidationError,
     "rng: expected a non-negative seed"),
    ("pi2-rng-type", lambda c: lrn.learn(c.dmp, lrn.Eq47Cost(), TINY, rng="seed"),  # type: ignore[arg-type]
     ValidationError, "rng: expected a numpy.random"),
    ("pi2-dmp", lambda c: lrn.learn("dmp", lrn.Eq47Cost()), ValidationError,  # type: ignore[arg-type]
     "dmp: expected a DMP"),
    ("pi2-cost", lambda c: lrn.learn(c.dmp, 42, TINY), ValidationError,  # type: ignore[arg-type]
     "cost: expected a cost object"),
    ("pi2-cost-goal", lambda c: lrn.learn(c.dmp, lrn.Eq47Cost(goal=(1, 2, 3)), TINY, rng=0), ShapeError,
     "goal: expected 2 values"),
    ("pi2-cost-negative", lambda c: lrn.Eq47Cost(q=-1), ValidationError, "q: expected a number >= 0"),
    ("lib-empty-name", lambda c: _with_library("l1.sqlite", lambda s: s.add("", c.dmp, system="uav2d"))(c),
     ValidationError, "name: expected a non-empty"),
    ("lib-duplicate", _twice, DuplicateNameError, "exists already"),
    ("lib-not-dmp", lambda c: _with_library("l2.sqlite", lambda s: s.add("a", "dmp", system="uav2d"))(c),  # type: ignore[arg-type]
     ValidationError, "dmp: expected an aeroprim"),
    ("lib-nan-metadata", lambda c: _with_library(
        "l3.sqlite", lambda s: s.add("a", c.dmp, system="uav2d", metadata={"x": float("nan")}))(c),
     ValidationError, "metadata['x']: expected finite"),
    ("lib-not-found", _with_library("l4.sqlite", lambda s: s.get("zzz")), NotFoundError, "no primitive named 'zzz'"),
    ("lib-corrupt", lambda c: lib.open_library(c.write("garbage.sqlite", b"garbage" * 100)), SchemaError,
     "not an SQLite database"),
    ("lib-foreign", _foreign_sqlite, SchemaError, "not an aeroprim library"),
    ("lib-newer", _newer_library, SchemaError, "schema version 99 is newer"),
    ("lib-import-foreign", lambda c: lib.import_primitive(c.npz("noreq.npz", t=T)), DataError, "no 'record' entry"),
    ("lib-synth-empty", _with_library("l5.sqlite", lambda s: lib.synthesize(s, [1.0, 2.0], system="uav2d")),
     NotFoundError, "no 2-dimensional primitives"),
]


def test_the_tables_are_large_and_distinct() -> None:
    ids = [c[0] for c in API_CASES] + [c[0] for c in CLI_CASES]
    assert len(ids) == len(set(ids))
    assert len(ids) >= 60
    documented = __doc__ or ""
    assert all(f"\n{case_id} " in documented for case_id in (c[0] for c in API_CASES))


@pytest.mark.parametrize(("call", "error", "fragment"), [c[1:] for c in API_CASES], ids=[c[0] for c in API_CASES])
def test_api_refuses(ctx: Ctx, call: Callable[[Ctx], Any], error: type[Exception], fragment: str) -> None:
    with pytest.raises(error) as info:
        call(ctx)
    if error is not FileNotFoundError:
        assert isinstance(info.value, AeroprimError)
        assert type(info.value).__module__ in ("aeroprim._errors", "aeroprim.library._synthesis")
    assert fragment in str(info.value), str(info.value)


# ---------------------------------------------------------------------------------------------------- the CLI
runner = CliRunner()


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    tmp = tmp_path_factory.mktemp("cli_inputs")
    np.savez(tmp / "demo.npz", t=T, y=Y)
    (tmp / "demo.csv").write_text("t,z\n" + "\n".join(f"{a},{b}" for a, b in zip(T, Y[:, 0], strict=True)))
    prim.save_dmp(tmp / "p.npz", prim.fit_dmp(T, Y, params=prim.DMPParams(n_basis=10)).dmp)
    (tmp / "bad.ulg").write_text("x")
    (tmp / "garbage.npz").write_bytes(b"PK\x03\x04garbage")
    return {"tmp": str(tmp), **{p.stem + p.suffix.replace(".", "_"): str(p) for p in tmp.iterdir()}}


#: (id, argv with {placeholders} from ``files``, error class name, message fragment)
CLI_CASES: list[tuple[str, list[str], str, str]] = [
    ("cli-imitate-missing", ["imitate", "{tmp}/nope.csv"], "FileNotFoundError", "nope.csv"),
    ("cli-imitate-dir", ["imitate", "{tmp}"], "IsADirectoryError", "Is a directory"),
    ("cli-imitate-n-basis", ["imitate", "{demo_npz}", "--n-basis", "0"], "ValidationError", "n_basis"),
    ("cli-imitate-too-many-bases", ["imitate", "{demo_npz}", "--n-basis", "500"], "ValidationError",
     "at least n_basis = 500"),
    ("cli-imitate-formulation", ["imitate", "{demo_npz}", "--formulation", "foo"], "UnknownNameError", "formulation"),
    ("cli-imitate-nan-policy", ["imitate", "{demo_npz}", "--nan-policy", "ignore"], "UnknownNameError", "nan_policy"),
    ("cli-imitate-window", ["imitate", "{demo_npz}", "--window", "1:a"], "ValidationError", "window"),
    ("cli-imitate-window-empty", ["imitate", "{demo_npz}", "--window", "5:9"], "DataError", "holds 0 sample(s)"),
    ("cli-imitate-fields", ["imitate", "{demo_npz}", "--fields", "q"], "UnknownNameError", "fields: 'q'"),
    ("cli-imitate-topic", ["imitate", "{demo_npz}", "--topic", "x"], "ValidationError", "topic"),
    ("cli-imitate-instance", ["imitate", "{demo_csv}", "--instance", "-1"], "ValidationError",
     "instance: expected an integer >= 0, got -1"),
    ("cli-imitate-resample", ["imitate", "{demo_npz}", "--resample-hz", "-3"], "ValidationError", "resample_hz"),
    ("cli-imitate-fake-ulog", ["imitate", "{bad_ulg}"], "DataError", "not a ULog file"),
    ("cli-imitate-garbage-npz", ["imitate", "{garbage_npz}"], "DataError", "not a readable NPZ"),
    ("cli-rollout-dt", ["rollout", "{p_npz}", "--dt", "0"], "ValidationError", "dt: expected a number > 0"),
    ("cli-rollout-dt-nan", ["rollout", "{p_npz}", "--dt", "nan"], "ValidationError", "dt: expected a finite"),
    ("cli-rollout-goal-size", ["rollout", "{p_npz}", "--goal", "1,2,3"], "ValidationError", "goal: expected 2"),
    ("cli-rollout-goal-text", ["rollout", "{p_npz}", "--goal", "a,b"], "ValidationError",
     "--goal: field 1 ('a') is not an ASCII decimal number"),
    ("cli-rollout-duration", ["rollout", "{p_npz}", "--duration", "-1"], "ValidationError", "duration"),
    ("cli-rollout-not-primitive", ["rollout", "{demo_npz}"], "DataError", "not an aeroprim primitive"),
    ("cli-rollout-out-suffix", ["rollout", "{p_npz}", "--out", "{tmp}/x.txt"], "ValidationError", "--out"),
    ("cli-heli-dt", ["simulate", "helicopter", "--dt", "0"], "ValidationError", "dt"),
    ("cli-heli-dt-long", ["simulate", "helicopter", "--dt", "100"], "ValidationError", "--dt: expected a step"),
    ("cli-heli-peak", ["simulate", "helicopter", "--target-peak", "90", "--deg"], "ValidationError", "--target-peak:"),
    ("cli-heli-phi-max", ["simulate", "helicopter", "--phi-max", "100", "--deg"], "ValidationError", "--phi-max:"),
    ("cli-heli-duration-inf", ["simulate", "helicopter", "--duration", "inf"], "ValidationError", "duration"),
    ("cli-heli-too-short", ["simulate", "helicopter", "--duration", "0.05"], "ValidationError",
     "--duration: expected at least (--n-basis - 1) * --dt = 0.29 s"),
    ("cli-uav-controller", ["simulate", "uav2d", "--controller", "pid"], "UnknownNameError", "--controller"),
    ("cli-uav-goal", ["simulate", "uav2d", "--goal", "1"], "ValidationError", "--goal"),
    ("cli-uav-kp", ["simulate", "uav2d", "--kp", "-1"], "ValidationError", "--kp:"),
    ("cli-uav-move-time", ["simulate", "uav2d", "--move-time", "30", "--duration", "20"], "ValidationError",
     "--duration: expected at least --move-time"),
    ("cli-uav-dt-tiny", ["simulate", "uav2d", "--dt", "1e-7"], "ValidationError", "--dt"),
    ("cli-mpc-horizon", ["mpc", "stabilize", "--horizon", "0"], "ValidationError", "horizon"),
    ("cli-mpc-goal", ["mpc", "stabilize", "--goal", "5,5,0"], "ValidationError", "goal"),
    ("cli-mpc-start", ["mpc", "stabilize", "--start", "1,1"], "ValidationError", "--start"),
    ("cli-mpc-q", ["mpc", "stabilize", "--q", "1,-1,1"], "ValidationError", "q: expected non-negative"),
    ("cli-mpc-integrator", ["mpc", "stabilize", "--integrator", "rk45"], "UnknownNameError", "integrator"),
    ("cli-mpc-resolution", ["mpc", "stabilize", "--resolution", "coarse"], "UnknownNameError", "--resolution"),
    ("cli-mpc-infeasible", ["mpc", "stabilize", "--preset", "paper", "--terminal", "--horizon", "2",
                            "--max-time", "0.4"],
     "SolverError", "Infeasible_Problem_Detected"),
    ("cli-mpc-track-shape", ["mpc", "track", "{demo_npz}"], "ShapeError", "states"),
    ("cli-mpc-track-missing", ["mpc", "track", "{tmp}/nope.npz"], "FileNotFoundError", "nope.npz"),
    ("cli-demos-list-csv", ["demos", "list", "{demo_csv}"], "DataError", "not a ULog file"),
    ("cli-demos-segment-field", ["demos", "segment", "{demo_csv}", "--field", "q"], "UnknownNameError", "'q'"),
    ("cli-demos-segment-threshold", ["demos", "segment", "{demo_csv}", "--field", "z", "--threshold", "-1"],
     "ValidationError", "threshold"),
]


def _argv(argv: list[str], files: dict[str, str]) -> list[str]:
    return [a.format(**files) for a in argv]


@pytest.mark.parametrize(("argv", "kind", "fragment"), [c[1:] for c in CLI_CASES], ids=[c[0] for c in CLI_CASES])
def test_cli_refuses_in_one_line(files: dict[str, str], argv: list[str], kind: str, fragment: str) -> None:
    result = runner.invoke(app, _argv(argv, files))
    assert result.exit_code == 2, (result.exit_code, result.stderr, result.exception)
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(f"aeroprim: error: {kind}: "), lines[0]
    assert fragment in lines[0], lines[0]
    assert "Traceback" not in result.stderr


@pytest.mark.parametrize("case", ["cli-rollout-dt", "cli-mpc-q", "cli-imitate-missing"])
def test_debug_reraises(files: dict[str, str], case: str) -> None:
    _, argv, kind, _ = next(c for c in CLI_CASES if c[0] == case)
    result = runner.invoke(app, ["--debug", *_argv(argv, files)])
    assert result.exit_code == 1
    assert type(result.exception).__name__ == kind
    assert not result.stderr.startswith("aeroprim: error:")


def test_debug_environment_variable_reraises(files: dict[str, str], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("AEROPRIM_DEBUG", "1")
    result = runner.invoke(app, _argv(["rollout", "{p_npz}", "--dt", "0"], files))
    assert isinstance(result.exception, ValidationError)


def test_usage_errors_exit_2_without_traceback() -> None:
    for argv in (["no-such-command"], ["imitate"], ["imitate", "x", "--n-basis", "abc"], ["rollout", "--bogus"]):
        result = runner.invoke(app, argv)
        assert result.exit_code == 2, argv
        assert result.stdout == ""
        assert "Traceback" not in result.stderr
        assert result.exception is None or isinstance(result.exception, SystemExit)


# ---------------------------------------------------------------------------------------------------- numerical edges
EDGE_COSTS = [np.full((6, 4), 3.0), np.full((6, 4), 1e308), np.geomspace(1.0, 1e300, 24).reshape(6, 4),
              np.r_[np.nan, np.inf, np.ones(22)].reshape(6, 4)]


@pytest.mark.parametrize("costs", EDGE_COSTS, ids=["equal", "huge-equal", "spread-1e300", "nan-inf"])
def test_pi2_probabilities_stay_finite_at_the_edges(costs: np.ndarray) -> None:
    p = probabilities(costs)
    assert np.all(np.isfinite(p)) and np.all(p >= 0)
    assert np.allclose(p.sum(axis=0), 1.0)
    assert np.all(p[~np.isfinite(costs)] == 0.0)


def test_uav_linearization_starts_at_rest_without_blowing_up() -> None:
    t = np.linspace(0.0, 10.0, 201)
    ref = ctl.Reference.from_samples(t, np.stack([0.1 * t, 0.05 * t], axis=1), names=("x", "y"))
    res = ctl.track(UNI, IOL, ref, np.zeros(3), dt=0.05)  # v = 0 at t = 0: the singularity of eq. 44
    assert np.all(np.isfinite(res.u)) and np.all(np.isfinite(res.x))
    assert res.max_error[0] < 0.5
