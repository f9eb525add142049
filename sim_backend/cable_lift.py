"""The cable-lift HOBM moved by a stiff lightweight robot (paper §4, Fig. 10).

The model (``models/cable_lift_hobm/cable_lift_hobm.xml``) is a fixed column,
two links turning about vertical axes with Table 1's mass data, and an ideal
balancer: a constant-tension cable from link 2's tip to the payload. The robot
holds the payload rigidly and moves it along a straight trapezoidal path
(:class:`~sim_backend.trajectory.TrapezoidalMove`), so the payload is a mocap
body driven every step, and the HOBM's links follow it only through the cable.

The robot's effort is the force it exerts on the payload,

    F(t) = m (a(t) - g) - T(t),

with ``m`` the payload mass, ``a`` its (prescribed, exact) acceleration, ``g``
the gravity vector and ``T`` the cable's force on the payload (tension ``m |g|``
along the cable, towards the tip). Whenever the tip is not straight above the
payload the cable pulls sideways: during the motion because the links lag
behind (their inertia and joint friction, the drag), after the stop because
they swing on (the oscillation). Both come out of the simulation; nothing is
added by hand.

Runs are batched with :class:`mujoco.batch.Batch`: one compiled model per set
of *structural* parameters (link data, column, gravity, time step), per-run
friction, damping and balancer tension set with ``expand``, the payload path
given as per-step mocap controls. Each run is cropped to its own motion and
dwell, and a run's numbers never depend on which runs share its batch or on
the thread count.
"""

from __future__ import annotations

import functools
import json
import math
from pathlib import Path
from typing import Any, Mapping, Sequence

import mujoco
import numpy as np

from sim_backend.errors import ParameterError, TrajectoryError
from sim_backend import kinematics
from sim_backend.backend import Parameter, RunOutcome, resolve_parameters
from sim_backend.cable_lift_batch import RESPONSES, _nsample, failed_run, simulate_chunk
from sim_backend.model import AnalysisDefaults, Model, Prepared, ReportSection
from sim_backend.trajectory import TrapezoidalMove

MODEL_DIR = Path(__file__).parent / "models" / "cable_lift_hobm"
MODEL_XML = MODEL_DIR / "cable_lift_hobm.xml"
#: bump when the simulation or the response definitions change: it is part of
#: every run's key in the result store
VERSION = "4"
#: runs simulated per Batch call (bounds the recorded arrays' memory:
#: 256 runs x 4000 steps x 11 sensors x 8 B = 90 MB)
CHUNK = 256
#: bytes a run holds per time step while simulated: 11 recorded sensors, the
#: mocap control and the acceleration (3 each), cable pull, |F| and time
BYTES_PER_STEP = 20 * 8
#: most bytes the arrays of one batch may take: long runs are batched fewer at a time
BATCH_BYTES = 1 << 30
#: shortest cable the lift allows [m]
MIN_CABLE = 0.1

_P = Parameter
_POS = dict(low=0.0, low_open=True)
_NONNEG = dict(low=0.0)
PARAMETERS: dict[str, Parameter] = {
    p.name: p
    for p in [
        # --- HOBM (paper Table 1) -------------------------------------------------
        _P("link1_mass", 30.97, "kg", "mass of link 1 (Table 1)", **_POS),
        _P("link1_length", 1.4, "m", "length of link 1, column axis to elbow axis (Table 1)", **_POS),
        _P("link1_com", 0.57, "m", "centre of mass of link 1 from the column axis (Table 1)", **_NONNEG),
        _P("link1_inertia", 9.28, "kg*m^2", "moment of inertia of link 1 about the vertical axis through its centre of mass (Table 1)", **_POS),
        _P("link2_mass", 23.56, "kg", "mass of link 2 (Table 1)", **_POS),
        _P("link2_length", 1.5, "m", "length of link 2, elbow axis to cable tip (Table 1)", **_POS),
        _P("link2_com", 0.74, "m", "centre of mass of link 2 from the elbow axis (Table 1)", **_NONNEG),
        _P("link2_inertia", 5.21, "kg*m^2", "moment of inertia of link 2 about the vertical axis through its centre of mass (Table 1)", **_POS),
        _P("column", [0.0, 0.0], "m", "column axis position [x, y] in the world frame", kind="vector2"),
        _P("column_height", 2.5, "m", "height of the links' plane (and of the cable's upper end) above the floor", **_POS),
        _P("cable_length", None, "m", "cable length at the start point; by default column_height - start z (set it only to check that the two agree)", **_POS),
        # --- payload, friction, integration ------------------------------------------
        _P("payload_mass", 30.0, "kg", "payload mass, balanced by the cable lift", **_POS),
        _P("friction", 10.0, "N*m", "Coulomb friction torque of both HOBM joints", **_NONNEG),
        _P("friction1", None, "N*m", "Coulomb friction torque of joint 1 (overrides friction)", **_NONNEG),
        _P("friction2", None, "N*m", "Coulomb friction torque of joint 2 (overrides friction)", **_NONNEG),
        _P("damping", 0.0, "N*m*s/rad", "viscous friction of both HOBM joints", **_NONNEG),
        _P("damping1", None, "N*m*s/rad", "viscous friction of joint 1 (overrides damping)", **_NONNEG),
        _P("damping2", None, "N*m*s/rad", "viscous friction of joint 2 (overrides damping)", **_NONNEG),
        _P("gravity", 9.81, "m/s^2", "gravitational acceleration (along -z)", **_NONNEG),
        _P("timestep", 0.002, "s", "integration time step (implicitfast)", low=0.0, low_open=True, high=0.01),
        _P("friction_timeconst", 0.004, "s", "time constant of MuJoCo's dry-friction constraint (solreffriction); smaller creeps less under a load below the friction limit", **_POS),
        _P("elbow", "right", "-", "HOBM elbow side: 'left' (phi2 > 0) or 'right' (phi2 < 0)", choices=("left", "right"), kind="text"),
        _P("min_margin", 0.1, "-", "smallest |sin(phi2)| the path may reach (HOBM singularity margin)", low=0.0, high=1.0),
        _P("lwr_base", [1.54, 0.15, 1.0], "m", "base of the LWR holding the payload [x, y, z]: 0.3 m from the middle of the default path, on the column side, where the whole path is in its reach (workspace analysis)", kind="vector3"),
        _P("lwr_yaw", 0.0, "rad", "yaw of the LWR's base about +z (workspace analysis)"),
        # --- trajectory -----------------------------------------------------------------
        _P("start", [1.3, 1.2, 1.0], "m", "payload start point [x, y, z] in the world frame", kind="vector3", section="trajectory"),
        _P("end", [2.3, -0.6, 1.0], "m", "payload end point [x, y, z] in the world frame", kind="vector3", section="trajectory"),
        _P("acceleration", 1.0, "m/s^2", "acceleration = deceleration of the trapezoidal profile", **_POS, section="trajectory"),
        _P("cruise_speed", 1.0, "m/s", "speed cap of the trapezoidal profile", **_POS, section="trajectory"),
        _P("dwell", 3.0, "s", "time at rest after the stop, to see the oscillations", **_NONNEG, section="trajectory"),
    ]
}
#: parameters a compiled model depends on (everything else is set per run)
STRUCTURAL = (
    "link1_mass", "link1_length", "link1_com", "link1_inertia",
    "link2_mass", "link2_length", "link2_com", "link2_inertia",
    "column", "column_height", "gravity", "timestep", "friction_timeconst",
)


def resolve(values: Mapping[str, Any], source: str = "parameters") -> dict[str, Any]:
    """Check parameter values and fill in defaults and derived values.

    Parameters
    ----------
    values : mapping
        Parameter name -> value; names must be in :data:`PARAMETERS`.
    source : str
        Where the values come from, for messages.

    Returns
    -------
    dict
        Every parameter, with ``friction1/2`` and ``damping1/2`` resolved and
        ``cable_length`` derived from ``column_height`` and the start height.

    Raises
    ------
    ParameterError
        For an unknown name or a value outside its domain, quoting both.
    """
    out = resolve_parameters(PARAMETERS, values, "cable_lift_hobm", source)
    for base in ("friction", "damping"):
        for j in ("1", "2"):
            if out[base + j] is None:
                out[base + j] = out[base]
    z0 = out["start"][2]
    derived = out["column_height"] - z0
    if out["cable_length"] is not None and abs(out["cable_length"] - derived) > 1e-6:
        detail = (f"cable_length = {out['cable_length']:g} m disagrees with "
                  f"column_height - start z = {out['column_height']:g} - {z0:g} = {derived:g} m; "
                  f"set only one of them")
        raise ParameterError(f"{source}: {detail}", key="cable_length", detail=detail)
    out["cable_length"] = derived
    for key in ("start", "end"):
        z = out[key][2]
        if out["column_height"] - z < MIN_CABLE:
            detail = (f"{key} z = {z:g} m is above the lift's reach: the payload must hang "
                      f"at least {MIN_CABLE:g} m below column_height = {out['column_height']:g} m")
            raise ParameterError(f"{source}: {detail}", key=key, detail=detail)
    return out


def move_of(v: Mapping[str, Any]) -> TrapezoidalMove:
    """The payload's move for resolved parameters ``v``."""
    return TrapezoidalMove(tuple(v["start"]), tuple(v["end"]), v["acceleration"], v["cruise_speed"], v["dwell"])


def check_path(v: Mapping[str, Any], source: str = "trajectory") -> tuple[float, float]:
    """Refuse a path the HOBM cannot follow (workspace, singularity); see :func:`kinematics.check_path`.

    The path is a straight segment, so sampling it every 5 mm (and at both
    ends) finds where it leaves the annulus or nears a singular configuration.
    Returns the joint angles at the start point. The verdict depends on the
    geometry only, so it is cached: a campaign checks each path once, and the
    message of a refused one is built afresh (it names times, which depend on
    the speed profile).
    """
    key = (tuple(v["start"]), tuple(v["end"]), v["link1_length"], v["link2_length"],
           tuple(v["column"]), v["elbow"], v["min_margin"])
    q0 = _path_verdict(key)
    if q0 is None:
        _check_path(v, source)  # raises with the time and position
    return q0


@functools.lru_cache(maxsize=256)
def _path_verdict(key) -> tuple[float, float] | None:
    start, end, l1, l2, column, elbow, min_margin = key
    v = {"start": list(start), "end": list(end), "link1_length": l1, "link2_length": l2,
         "column": list(column), "elbow": elbow, "min_margin": min_margin,
         "acceleration": 1.0, "cruise_speed": 1.0, "dwell": 0.0}
    try:
        return _check_path(v, "trajectory")
    except TrajectoryError:
        return None


def _check_path(v: Mapping[str, Any], source: str) -> tuple[float, float]:
    move = move_of(v)
    if not move.length < 1e3:
        # no HOBM reaches that far: judge the end points alone (sampling the path would not end)
        ends = np.array([move.start, move.end], dtype=float)
        if not np.isfinite(ends).all() or not math.isfinite(move.length):
            raise TrajectoryError(f"{source}: the path from {list(move.start)} to {list(move.end)} m "
                                  "is not a finite length")
        kinematics.check_path(ends, np.array([0.0, move.motion_time]), v["link1_length"], v["link2_length"],
                              tuple(v["column"]), v["elbow"], v["min_margin"], what=source)
    n = max(2, int(math.ceil(move.length / 0.005)) + 1)
    s = np.linspace(0.0, move.length, n)
    pts = np.asarray(move.start) + s[:, None] * move.direction
    # time at which the payload passes each point, for the message
    t_grid = np.linspace(0.0, move.motion_time, 2001)
    s_grid = move.profile(t_grid)[0]
    times = np.interp(s, s_grid, t_grid)
    phi1, phi2 = kinematics.check_path(
        pts, times, v["link1_length"], v["link2_length"], tuple(v["column"]),
        v["elbow"], v["min_margin"], what=source,
    )
    return float(phi1[0]), float(phi2[0])


def build_spec(v: Mapping[str, Any]) -> mujoco.MjSpec:
    """The model's MjSpec with resolved parameters ``v`` written into its named elements."""
    spec = mujoco.MjSpec.from_file(str(MODEL_XML))
    spec.option.timestep = v["timestep"]
    spec.option.gravity = [0.0, 0.0, -v["gravity"]]
    col = spec.body("column")
    col.pos = [v["column"][0], v["column"][1], 0.0]
    spec.geom("column_geom").fromto = [0, 0, 0, 0, 0, v["column_height"]]
    l1, l2 = spec.body("link1"), spec.body("link2")
    l1.pos = [0.0, 0.0, v["column_height"]]
    for body, k in ((l1, "link1"), (l2, "link2")):
        body.mass = v[f"{k}_mass"]
        body.ipos = [v[f"{k}_com"], 0.0, 0.0]
        # a slender bar along x: the vertical and transverse moments are Table 1's,
        # the axial one small (it never enters: the joints are vertical)
        body.inertia = [min(0.1, v[f"{k}_inertia"]), v[f"{k}_inertia"], v[f"{k}_inertia"]]
        spec.geom(f"{k}_geom").fromto = [0, 0, 0, v[f"{k}_length"], 0, 0]
    l2.pos = [v["link1_length"], 0.0, 0.0]
    spec.site("tip").pos = [v["link2_length"], 0.0, 0.0]
    for j in ("phi1", "phi2"):
        spec.joint(j).solref_friction = [v["friction_timeconst"], 1.0]
    return spec


def point_spec(v: Mapping[str, Any]) -> mujoco.MjSpec:
    """A spec with every per-run value too, its start state as keyframe ``start``."""
    spec = build_spec(v)
    spec.joint("phi1").frictionloss = v["friction1"]
    spec.joint("phi2").frictionloss = v["friction2"]
    spec.joint("phi1").damping[0] = v["damping1"]
    spec.joint("phi2").damping[0] = v["damping2"]
    spec.actuator("balancer").biasprm[0] = -v["payload_mass"] * v["gravity"]
    spec.body("payload").pos = list(v["start"])
    phi1, phi2 = check_path(v)
    key = spec.add_key()
    key.name = "start"
    key.qpos = [phi1, phi2]
    key.mpos = list(v["start"])
    return spec


@functools.lru_cache(maxsize=32)
def _compiled(structural_json: str) -> mujoco.MjModel:
    return build_spec(json.loads(structural_json)).compile()


def _structural_key(v: Mapping[str, Any]) -> str:
    return json.dumps({k: v[k] for k in STRUCTURAL}, sort_keys=True)


class CableLiftBackend(Model):
    """The cable-lift HOBM as a DOE model (see the module docstring).

    Responses, all [N], over each run's cycle (motion + dwell):

    * ``peak_effort``: max |F(t)| over the whole cycle;
    * ``peak_effort_motion``: max |F| while the payload moves (t <= stop time);
    * ``peak_effort_after_stop``: max |F| during the dwell (t > stop time);
    * ``peak_effort_horizontal``: max of the horizontal part sqrt(Fx^2 + Fy^2);
    * ``peak_effort_accelerating``: max |F| while the payload speeds up
      (t <= the end of the acceleration phase);
    * ``peak_effort_braking``: max |F| from there to the stop (the cruise, if the
      profile reaches it, and the deceleration).

    The three phases partition the cycle, so ``peak_effort`` is exactly the
    largest of ``peak_effort_accelerating``, ``peak_effort_braking`` and
    ``peak_effort_after_stop`` (declared in :attr:`maxima`): each phase's peak is a
    smooth function of the factors where the overall peak has a ridge (the two
    mechanisms trading places), which a surrogate of the components can follow.

    Each phase's peak is read from the phase's own smooth piece of F(t), its ends
    extrapolated from inside the phase and a peak between steps located by a
    parabola (:func:`sim_backend.peaks.phase_peaks`), so it does not jump when the
    phase boundaries cross a time step.

    Its trace (``simulate``, ``traces/``) has the columns of :data:`sim_backend.cable_lift_batch.TRACE_COLUMNS`;
    its one event is ``stop_time``, the end of the payload's motion [s].
    """

    name = "cable_lift_hobm"
    readmes = ("models/cable_lift_hobm/README.md",)
    version = VERSION
    parameters = PARAMETERS
    responses = RESPONSES
    labels = {
        "peak_effort_motion": "peak effort during the motion",
        "peak_effort_after_stop": "peak effort after the stop",
        "peak_effort_horizontal": "peak horizontal effort",
        "peak_effort_accelerating": "peak effort while accelerating",
        "peak_effort_braking": "peak effort while braking",
        "payload_mass": "payload mass",
    }
    sources = (MODEL_XML,)
    capabilities = frozenset({"simulate", "trace", "export_mjcf", "task", "events"})
    #: the three phases partition the cycle: the overall peak is the largest phase peak
    maxima = {"peak_effort": ("peak_effort_accelerating", "peak_effort_braking", "peak_effort_after_stop")}
    #: the paper's Fig. 11: the acceleration keeping the peak effort at or below
    #: 120 N, and the friction tuned for the feasible window and the optimum
    analysis_defaults = AnalysisDefaults(target=120.0, solve="acceleration", side="upper",
                                         tune="friction", response="peak_effort")
    #: the paper's Fig. 10: link angles after the stop, and the efforts per run
    report_sections = (
        ReportSection("oscillation", responses=tuple(RESPONSES),
                      roles={"after_stop": "peak_effort_after_stop", "overall": "peak_effort"}),
    )

    # ------------------------------------------------------------------ hooks
    def _engine_version(self) -> str:
        return mujoco.__version__

    def _resolve(self, values: Mapping[str, Any], source: str) -> dict[str, Any]:
        return resolve(values, source)

    def _check(self, resolved: Mapping[str, Any]) -> None:
        check_path(resolved)

    def check_study(self, fixed: Mapping[str, Any], factor_parameters: Sequence[str],
                    responses: Sequence[str]) -> list[tuple[str, str]]:
        """A factor that fixed per-joint values override; an after-stop response without a dwell."""
        problems = []
        for base in ("friction", "damping"):
            joints = (base + "1", base + "2")
            if base in factor_parameters and all(fixed.get(j) is not None for j in joints):
                problems.append((base, f"the factor setting {base!r} has no effect: fixed {joints[0]} and "
                                       f"{joints[1]} override it for both joints; vary {joints[0]} or "
                                       f"{joints[1]}, or remove them from [model]"))
        dwell = fixed.get("dwell", PARAMETERS["dwell"].default)
        if "dwell" not in factor_parameters and dwell == 0 and "peak_effort_after_stop" in responses:
            problems.append(("dwell", "dwell = 0 leaves no time after the stop, so response "
                                      "'peak_effort_after_stop' is undefined; give a dwell > 0 or drop the response"))
        return problems

    def conditions(self, fixed: Mapping[str, Any]) -> str:
        """The path, its length, the profile's cruise speed, the dwell and the cable, in one sentence."""
        v = {k: p.default for k, p in self.parameters.items()}
        v.update(fixed)
        a, b = np.asarray(v["start"], float), np.asarray(v["end"], float)
        xyz = lambda q: "(" + ", ".join(f"{x:g}" for x in q) + ")"  # noqa: E731
        cable = float(v["column_height"]) - float(a[2])
        return (f"A straight {np.linalg.norm(b - a):.3g} m move of the payload from {xyz(a)} m to {xyz(b)} m "
                f"on a trapezoidal profile (cruise at most {float(v['cruise_speed']):g} m/s), then "
                f"{float(v['dwell']):g} s at rest; the payload hangs on a {cable:.3g} m cable from the "
                f"HOBM's links {float(v['column_height']):g} m up.")

    def _task(self, v: Mapping[str, Any]) -> dict:
        move = move_of(v)
        t = np.linspace(0.0, move.motion_time, 401)
        xyz = move.sample(t)[0]
        return {
            "hobm": {
                "base": tuple(v["column"]),
                "l1": v["link1_length"],
                "l2": v["link2_length"],
                "elbow": v["elbow"],
                "z_range": (0.0, v["column_height"] - MIN_CABLE),
            },
            "lwr": {"base": tuple(v["lwr_base"]), "yaw": v["lwr_yaw"]},
            "path": {"t": t, "xyz": xyz},
        }

    def _run_bytes(self, v: Mapping[str, Any]) -> tuple[float, str, str]:
        move = move_of(v)
        if not move.length < 1e3:
            return 0.0, "", ""  # a path no HOBM follows: check_path says why
        steps = move.duration / v["timestep"] + 1.0
        if v["timestep"] < PARAMETERS["timestep"].default:
            key = "timestep"
        elif move.dwell >= move.motion_time:
            key = "dwell"
        else:
            key = "acceleration" if move.peak_speed < move.cruise_speed else "cruise_speed"
        why = (f"{steps:.3g} time steps of {v['timestep']:g} s over {move.motion_time:.4g} s of motion "
               f"and {move.dwell:g} s of dwell")
        return steps * BYTES_PER_STEP, key, why

    def _events(self, v: Mapping[str, Any]) -> dict[str, float]:
        return {"stop_time": move_of(v).motion_time}

    def _mjcf(self, v: Mapping[str, Any]) -> str:
        """Every parameter of the point is in the file: link data, friction and
        damping on the joints, the balancer's tension for the payload mass, and
        keyframe ``start`` (HOBM joint angles from inverse kinematics, payload at
        the start point). The payload's path itself is not in the file (the
        robot drives the mocap body)."""
        return point_spec(v).to_xml()

    # ------------------------------------------------------------------ runs
    def run_batch(
        self,
        prepared: Prepared,
        points: Sequence[Mapping[str, float]],
        nthread: int = 1,
        traces: bool = False,
    ) -> list[RunOutcome]:
        """Simulate each point (overrides of the fixed parameters); outcomes in order."""
        outcomes: list[RunOutcome | None] = [None] * len(points)
        groups: dict[str, list[tuple[int, dict, TrapezoidalMove, tuple]]] = {}
        for i, point in enumerate(points):
            try:
                v = resolve({**prepared.fixed, **point}, f"run {i}")
                move = move_of(v)
                q0 = check_path(v)
            except (ParameterError, TrajectoryError) as exc:
                outcomes[i] = failed_run(str(exc))
                continue
            groups.setdefault(_structural_key(v), []).append((i, v, move, q0))
        for key, members in groups.items():
            model = _compiled(key)
            dt = model.opt.timestep
            # similar lengths together: less simulated time wasted past each run's end
            members.sort(key=lambda m: (_nsample(m[2], dt), m[0]))
            c = 0
            while c < len(members):
                # as many runs as fit in BATCH_BYTES (members are sorted by length)
                size = CHUNK
                while size > 1 and (min(size, len(members) - c) * BYTES_PER_STEP
                                    * _nsample(members[min(c + size, len(members)) - 1][2], dt)) > BATCH_BYTES:
                    size //= 2
                chunk = members[c : c + size]
                c += size
                for (i, *_), out in zip(chunk, simulate_chunk(model, chunk, nthread, traces)):
                    outcomes[i] = out
        return outcomes  # type: ignore[return-value]


