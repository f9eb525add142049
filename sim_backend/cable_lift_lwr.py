"""The LWR of Tables 2-3 carrying the swinging cable-lift HOBM, as a study model (``cable_lift_lwr``).

Each run simulates the cable lift (:mod:`sim_backend.cable_lift`: the payload on its
straight trapezoidal path, the HOBM's links swinging on the cable, the force ``F(t)``
the robot exerts on the payload) and then the LWR carrying the payload at its flange,
``tau = tau_lm + J_p^T F`` along the joint path (:mod:`sim_backend.cable_lift_lwr_method`),
read out against the robot's ratings. The MJCF it exports joins the LWR and the HOBM in
one model (:func:`joined_spec`), which :mod:`sim_backend.cable_lift_lwr_check` simulates
forward to check the rigid, perfectly tracking robot the torques assume.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import mujoco
import numpy as np

from sim_backend import cable_lift, lwr
from sim_backend.backend import RunOutcome
from sim_backend.cable_lift import CableLiftBackend
from sim_backend.cable_lift_lwr_method import (_CABLE, COMPONENTS, PARAMETERS, PHASES, RESPONSES, VERSION, JointPath,
                                               joint_path, lwr_torques, resolve, responses_of, trace_frame)
from sim_backend.errors import ParameterError, TrajectoryError
from sim_backend.model import AnalysisDefaults, Model, Prepared, ReportSection, failed_outcome


# ---------------------------------------------------------------------------- the model
class CableLiftLwrBackend(Model):
    """The LWR carrying the cable-lift HOBM's payload, sized by its joint ratings (study model ``cable_lift_lwr``).

    Every cable-lift parameter applies as in ``cable_lift_hobm`` (the path, the
    HOBM, friction, the LWR's ``lwr_base`` and ``lwr_yaw``), plus the LWR's
    ratings ``rated_torque`` [N*m] and ``rated_speed`` [rad/s] (default a UR10
    CB3's) and ``lwr_singularity_margin``.

    Responses (utilisations are ``|tau_i(t)| / rated_torque_i``, [-]):

    * ``peak_torque_utilisation``: the largest utilisation over joints and the
      cycle; exactly the largest of the 18 components
      ``torque_utilisation{i}_{accelerating|braking|after_stop}`` (joint i, phase;
      declared in :attr:`maxima`);
    * ``limiting_joint`` (1-6) and ``limiting_phase`` (1 accelerating, 2 braking,
      3 after the stop): where that largest utilisation falls, coded [-];
    * ``peak_tau{i}`` [N*m], ``torque_utilisation{i}`` [-], ``speed_utilisation{i}``
      (``|theta_i'| / rated_speed_i``) [-] per joint, ``peak_speed_utilisation`` [-];
    * the cable-lift responses (``peak_effort`` [N] and its phase peaks), and
      ``proxy_utilisation`` = ``peak_effort / proxy_force`` [-], for comparison with
      the paper's 120 N proxy.
    """

    name = "cable_lift_lwr"
    version = VERSION
    readmes = ("models/cable_lift_lwr/README.md", "models/cable_lift_hobm/README.md", "models/lwr6/README.md")
    parameters = PARAMETERS
    responses = RESPONSES
    labels = {
        "peak_torque_utilisation": "peak joint torque utilisation",
        "peak_speed_utilisation": "peak joint speed utilisation",
        "limiting_joint": "limiting joint (1-6)",
        "limiting_phase": "limiting phase (1 accel., 2 braking, 3 after stop)",
        "proxy_utilisation": "peak effort / proxy force",
        **{f"peak_tau{i}": f"peak torque of LWR joint {i}" for i in range(1, 7)},
        **{f"torque_utilisation{i}": f"torque utilisation of joint {i}" for i in range(1, 7)},
        **{f"speed_utilisation{i}": f"speed utilisation of joint {i}" for i in range(1, 7)},
        **{f"torque_utilisation{i}_{p}": f"torque utilisation of joint {i}, {p.replace('_', ' ')}"
           for i in range(1, 7) for p in PHASES},
        **CableLiftBackend.labels,
    }
    sources = (cable_lift.MODEL_XML, lwr.LWR_XML)
    capabilities = frozenset({"simulate", "trace", "export_mjcf", "task", "events"})
    maxima = {"peak_torque_utilisation": COMPONENTS, **CableLiftBackend.maxima}
    #: the largest acceleration keeping every joint at or below its rated torque
    analysis_defaults = AnalysisDefaults(target=1.0, solve="acceleration", side="upper", tune="friction",
                                         response="peak_torque_utilisation")
    #: the joints against their ratings, the limit map and the 120 N proxy beside them
    report_sections = (
        ReportSection("joint_utilisation", responses=tuple(f"torque_utilisation{i}" for i in range(1, 7)),
                      roles={"overall": "peak_torque_utilisation", "joint": "limiting_joint",
                             "phase": "limiting_phase", "proxy": "proxy_utilisation"},
                      trace={**{f"utilisation{i}": "-" for i in range(1, 7)},
                             **{f"tau{i}": "N*m" for i in range(1, 7)}}),
    )

    def __init__(self):
        self._cable = CableLiftBackend()

    # ------------------------------------------------------------------ hooks
    def _engine_version(self) -> str:
        return mujoco.__version__

    def _resolve(self, values: Mapping[str, Any], source: str) -> dict[str, Any]:
        return resolve(values, source)

    def _check(self, v: Mapping[str, Any]) -> None:
        cable_lift.check_path(v)
        joint_path(v)

    def check_study(self, fixed, factor_parameters, responses):
        return self._cable.check_study(fixed, factor_parameters, responses)

    def _run_bytes(self, v):
        need, key, why = self._cable._run_bytes(v)
        # ~1 kB per step besides the cable lift's 160 B: 54 spline columns, the joint arrays, the trace
        return need * 7, key, why

    def _task(self, v: Mapping[str, Any]) -> dict:
        return self._cable._task(v)

    def _events(self, v: Mapping[str, Any]) -> dict[str, float]:
        return self._cable._events(v)

    def _mjcf(self, v: Mapping[str, Any]) -> str:
        """The LWR and the HOBM joined at the flange (:func:`joined_mjcf`), every per-run value
        in the file and keyframe ``start`` on the path; the torques are not in the file."""
        return joined_mjcf(v)

    # ------------------------------------------------------------------ runs
    def run_batch(self, prepared: Prepared, points: Sequence[Mapping[str, Any]], nthread: int = 1,
                  traces: bool = False) -> list[RunOutcome]:
        """Simulate the cable lift for every point (batched), then the LWR's torques of each."""
        outcomes: list[RunOutcome | None] = [None] * len(points)
        todo: list[tuple[int, dict, JointPath]] = []
        for i, point in enumerate(points):
            try:
                v = resolve({**prepared.fixed, **point}, f"run {i}")
                cable_lift.check_path(v, f"run {i}")
                todo.append((i, v, joint_path(v)))
            except (ParameterError, TrajectoryError) as exc:
                outcomes[i] = failed_outcome(RESPONSES, str(exc))
        if todo:
            fixed = {k: x for k, x in prepared.fixed.items() if k in _CABLE}
            cable_points = [{k: x for k, x in points[i].items() if k in _CABLE} for i, _, _ in todo]
            cprep = Prepared(fixed, cable_lift.resolve(fixed, "fixed parameters"), "")
            runs = self._cable.run_batch(cprep, cable_points, nthread, traces=True)
            for (i, v, path), run in zip(todo, runs):
                outcomes[i] = self._one(v, path, run, traces)
        return outcomes  # type: ignore[return-value]

    def _one(self, v, path: JointPath, run: RunOutcome, traces: bool) -> RunOutcome:
        if run.status != "done":
            return failed_outcome(RESPONSES, run.reason)
        trace = run.extra["trace"]
        t = trace["t"].to_numpy()
        force = np.column_stack([trace[c].to_numpy() for c in ("fx", "fy", "fz")])
        move = cable_lift.move_of(v)
        result = lwr_torques(path, move, t, force, v["gravity"])
        responses = {**responses_of(result, move, v["rated_torque"], v["rated_speed"]), **run.responses}
        responses["proxy_utilisation"] = run.responses["peak_effort"] / v["proxy_force"]
        # a run without a dwell has no after-stop phase: those peaks are NaN by definition
        if not all(math.isfinite(x) for k, x in responses.items() if not k.endswith("after_stop")):
            return failed_outcome(RESPONSES, "non-finite joint torque")
        extra = {k: x for k, x in run.extra.items() if k != "trace"}
        if traces:
            extra["trace"] = trace_frame(result, v["rated_torque"], trace)
        return RunOutcome("done", responses, "", steps=run.steps, extra=extra)


# ---------------------------------------------------------------------------- forward check
#: prefix of the LWR's element names inside the joined model
LWR_PREFIX = "lwr/"


def joined_spec(v: Mapping[str, Any]) -> mujoco.MjSpec:
    """The LWR and the cable-lift HOBM in one model, the payload joined to the flange (ball).

    The cable-lift model of the point (:func:`sim_backend.cable_lift.build_spec`,
    with its friction, damping and balancer tension) with the payload made a free
    body of mass ``payload_mass`` (a point mass: 1e-6 kg*m^2 moments) instead of a
    mocap body, the LWR of ``lwr6.xml`` attached at ``lwr_base`` turned by
    ``lwr_yaw`` (names prefixed :data:`LWR_PREFIX`), a ``connect`` (ball) equality
    ``flange_payload`` between the flange site and the payload's ``grip`` site (only
    forces pass, as the model assumes), and
    ``motor`` actuators ``motor1..6`` on the LWR's joints (ctrl = torque [N*m]).
    """
    spec = cable_lift.build_spec(v)
    spec.joint("phi1").frictionloss = v["friction1"]
    spec.joint("phi2").frictionloss = v["friction2"]
    spec.joint("phi1").damping[0] = v["damping1"]
    spec.joint("phi2").damping[0] = v["damping2"]
    spec.actuator("balancer").biasprm[0] = -v["payload_mass"] * v["gravity"]
    payload = spec.body("payload")
    payload.mocap = False
    payload.pos = list(v["start"])
    payload.add_freejoint(name="payload_free")
    payload.explicitinertial = True
    payload.mass = v["payload_mass"]
    payload.inertia = [1e-6, 1e-6, 1e-6]
    payload.ipos = [0.0, 0.0, 0.0]  # the mass at the grip (the frame's origin)
    payload.iquat = [1.0, 0.0, 0.0, 0.0]
    robot = mujoco.MjSpec.from_file(str(lwr.LWR_XML))
    robot.option.timestep = spec.option.timestep  # the cable lift's step for both (no attach conflict)
    half = 0.5 * v["lwr_yaw"]
    frame = spec.worldbody.add_frame(pos=list(v["lwr_base"]), quat=[math.cos(half), 0.0, 0.0, math.sin(half)])
    frame.attach_body(robot.body("base"), LWR_PREFIX, "")
    spec.add_equality(name="flange_payload", type=mujoco.mjtEq.mjEQ_CONNECT, objtype=mujoco.mjtObj.mjOBJ_SITE,
                      name1=LWR_PREFIX + lwr.FLANGE_SITE, name2="grip")
    for j in lwr.JOINTS:
        spec.add_actuator(name="motor" + j.removeprefix("joint"), target=LWR_PREFIX + j,
                          trntype=mujoco.mjtTrn.mjTRN_JOINT, gainprm=[1.0] + [0.0] * 9)
    return spec


def start_qpos(m: mujoco.MjModel, v: Mapping[str, Any], theta0=None) -> np.ndarray:
    """The joined model's state at t = 0 (qpos of shape (nq,)): the LWR at the start of its joint
    path (or ``theta0`` [rad]), the HOBM's tip above the start point, the payload at the flange."""
    d = mujoco.MjData(m)
    theta0 = joint_path(v).theta[0] if theta0 is None else theta0
    d.qpos[[m.joint(LWR_PREFIX + j).qposadr[0] for j in lwr.JOINTS]] = theta0
    d.qpos[[m.joint(j).qposadr[0] for j in ("phi1", "phi2")]] = cable_lift.check_path(v)
    mujoco.mj_kinematics(m, d)
    flange = m.site(LWR_PREFIX + lwr.FLANGE_SITE).id
    pq = m.joint("payload_free").qposadr[0]
    d.qpos[pq: pq + 3] = d.site_xpos[flange]
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, d.site_xmat[flange])
    d.qpos[pq + 3: pq + 7] = quat  # the grip site sits at the payload's origin, unrotated
    return d.qpos.copy()


def joined_mjcf(v: Mapping[str, Any]) -> str:
    """The joined model of a point (:func:`joined_spec`) as self-contained MJCF, keyframe ``start`` at t = 0."""
    spec = joined_spec(v)
    qpos = start_qpos(spec.compile(), v)
    key = spec.add_key()
    key.name = "start"
    key.qpos = qpos.tolist()
    return spec.to_xml()
