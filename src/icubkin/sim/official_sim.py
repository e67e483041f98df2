"""The official iCub (``icub-models``) in MuJoCo, free-standing on its sole contacts.

MuJoCo compiles the package's URDF itself (meshes, the 39 ``<inertial>`` elements, joint ranges), so
the simulated robot is the official model, not a re-export: at equal joint values its body poses and
centre of mass equal :func:`icubkin.icub_urdf`'s to rounding (a test checks it). On top of the URDF:

- **Floating base.** ``root_link`` gets a ``<freejoint name="base">``; nothing else holds the robot:
  no weld, no equality constraint, no force on the base. MuJoCo's world frame is the floating tree's
  world frame (z up, ground plane z = 0); :func:`qpos_from_q` maps icubkin's ``q`` (base x, y, z,
  yaw, pitch, roll, then the joints) to MuJoCo's state.
- **Contacts.** Each foot touches the floor through its URDF collision box (0.16 x 0.072 x 0.001 m,
  centred 10 mm below the ``*_sole`` frame: the URDF places it there), named ``l_sole_box`` /
  ``r_sole_box``, with friction :attr:`ContactSettings.friction`, elliptic cones and a 5 ms contact
  time constant. Every other
  collision mesh collides with the floor only (never with the robot), so a knee, a hand or the
  pelvis on the floor shows up as a contact: the balance run counts it as a fall.
- **Servos.** Each of the 32 joints has a position servo ``tau = kp (q_ref - q) - kv qdot``
  clipped to the joint's torque limit (:class:`ServoSettings`, values stated there), with the
  motor's reflected rotor inertia (armature) and viscous friction on the joint.

Units SI: metres, radians, newtons, newton-metres, seconds.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import numpy as np

from ..robots.icub.official import DEFAULT_MODEL, icub_urdf, icub_urdf_file
from ._backend import import_mujoco, rendering_error
from .simulation import q_from_qpos, qpos_from_q

__all__ = ["ContactSettings", "OfficialSim", "ServoSettings", "official_spec", "SOLE_GEOMS", "URDF_TORQUE_PLACEHOLDER"]

#: The sole contact geoms, per foot: the URDF's collision boxes of ``l_foot`` / ``r_foot``.
SOLE_GEOMS = {"l": "l_sole_box", "r": "r_sole_box"}
#: ``icub-models`` writes ``effort="50000"`` where it knows no torque limit (torso, arms, head).
URDF_TORQUE_PLACEHOLDER = 50000.0

_FLOOR, _ROBOT = 1, 2  # contype bits: the floor touches everything, robot geoms never each other


@dataclass(frozen=True)
class ServoSettings:
    """Position servo gains per joint group, and the joint's motor terms.

    ``kp`` [N m/rad] and ``kv`` [N m s/rad] by group prefix (``leg`` = ``*_hip_*``, ``*_knee``,
    ``*_ankle_*``; ``torso``; ``arm`` = shoulders, elbows, wrists; ``neck``). They are this
    simulation's choices, not the iCub's firmware PIDs (which act on PWM duty cycles): stiff enough
    that the legs sag less than 5 mrad under the robot's weight on one foot, damped to a damping
    ratio near 1 with the armature below. Torque limits: the URDF's ``effort`` where it gives one
    (legs: 55.5 N m hip pitch, 37 N m the others); where it writes the placeholder 50000,
    :attr:`torque_caps` (our assumption, stated in docs/balance.md). ``armature`` [kg m^2] is the
    rotor inertia seen at the joint (about 1e-6 kg m^2 times a 100:1 gear squared), ``damping``
    [N m s/rad] the joint's viscous friction.
    """

    kp: dict = field(default_factory=lambda: {"leg": 3000.0, "torso": 2000.0, "arm": 300.0, "neck": 100.0})
    kv: dict = field(default_factory=lambda: {"leg": 200.0, "torso": 50.0, "arm": 5.0, "neck": 1.0})
    torque_caps: dict = field(default_factory=lambda: {"leg": 55.5, "torso": 50.0, "arm": 20.0, "neck": 10.0})
    armature: float = 0.01
    damping: float = 0.5

    @staticmethod
    def group(joint: str) -> str:
        """``leg``, ``torso``, ``arm`` or ``neck`` for an official joint name."""
        for g, keys in (("leg", ("hip", "knee", "ankle")), ("torso", ("torso",)), ("neck", ("neck",))):
            if any(k in joint for k in keys):
                return g
        return "arm"


@dataclass(frozen=True)
class ContactSettings:
    """Floor contact: sliding, torsional, rolling friction (MuJoCo's three), the physics step [s], and
    the contact's time constant [s] (MuJoCo's ``solref``, critically damped).

    ``timeconst`` 5 ms rather than MuJoCo's default 20 ms: with the default the 33 kg robot sinks
    about a millimetre into the floor and its feet creep 2 mm under the lateral forces two
    position-controlled legs press into the floor during the squat; at 5 ms they creep 0.4 mm (a
    time constant must stay at least two physics steps, MuJoCo's stability rule).
    """

    friction: tuple = (1.0, 0.02, 0.0001)
    timestep: float = 0.001
    impratio: float = 10.0
    timeconst: float = 0.005


def _urdf_text(name: str) -> tuple[str, dict[str, float]]:
    """The URDF of ``name`` with absolute mesh paths, MuJoCo's compiler options, and the joints' efforts."""
    path = icub_urdf_file(name)
    share = path.parents[2]
    text = path.read_text().replace("package://iCub/", str(share) + "/")
    text = re.sub(r"<gazebo.*?</gazebo>", "", text, flags=re.S)
    root = ET.fromstring(text)
    efforts: dict[str, float] = {}
    for j in root.findall("joint"):
        lim = j.find("limit")
        if j.get("type") in ("revolute", "prismatic", "continuous") and lim is not None:
            efforts[str(j.get("name"))] = float(lim.get("effort", "inf"))
    # fusestatic: fixed links fold into their moving parents (the sole frames are read from icubkin's
    # tree instead); discardvisual off keeps the meshes for the pictures.
    compiler = '<mujoco><compiler discardvisual="false" fusestatic="true" strippath="false"/></mujoco>'
    text = re.sub(r"(<robot[^>]*>)", r"\1" + compiler, text, count=1)
    return text, efforts


def official_spec(
    name: str = DEFAULT_MODEL, servos: ServoSettings | None = None, contact: ContactSettings | None = None
):
    """A ``mujoco.MjSpec`` of the official model ``name``, free-standing (see the module docstring)."""
    mj = import_mujoco()
    servos = servos or ServoSettings()
    contact = contact or ContactSettings()
    text, efforts = _urdf_text(name)
    spec = mj.MjSpec.from_string(text)
    spec.option.timestep = contact.timestep
    spec.option.integrator = mj.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mj.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = contact.impratio
    spec.body("root_link").add_freejoint(name="base")
    for g in spec.geoms:
        if g.contype or g.conaffinity:  # a URDF collision geom
            g.contype, g.conaffinity = _ROBOT, _FLOOR
            if g.type == mj.mjtGeom.mjGEOM_BOX:  # the feet's only boxes are the soles
                g.name = SOLE_GEOMS["l" if g.parent.name.startswith("l_") else "r"]
                g.condim = 4  # sliding and torsional friction: a foot neither slides nor spins
                g.friction = list(contact.friction)
                g.solref = [contact.timeconst, 1.0]
    world = spec.worldbody
    spec.add_texture(
        name="grid",
        type=mj.mjtTexture.mjTEXTURE_2D,
        builtin=mj.mjtBuiltin.mjBUILTIN_CHECKER,
        width=256,
        height=256,
        rgb1=[0.84, 0.85, 0.87],
        rgb2=[0.70, 0.72, 0.75],
    )
    grid = spec.add_material(name="grid", texrepeat=[8, 8], texuniform=True)
    grid.textures[mj.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    floor = world.add_geom(name="floor", type=mj.mjtGeom.mjGEOM_PLANE, size=[4, 4, 0.1], material="grid")
    floor.contype = floor.conaffinity = _FLOOR
    floor.friction = list(contact.friction)
    floor.solref = [contact.timeconst, 1.0]
    world.add_light(pos=[0.5, -1.0, 3.0], dir=[-0.2, 0.3, -1.0], diffuse=[0.8, 0.8, 0.8], castshadow=False)
    cam = world.add_camera(name="track", pos=[-0.9, 1.6, 0.8], mode=mj.mjtCamLight.mjCAMLIGHT_TRACKCOM)
    cam.targetbody = "root_link"
    cam.mode = mj.mjtCamLight.mjCAMLIGHT_TARGETBODYCOM
    for j in spec.joints:
        if j.name == "base":
            continue
        grp = servos.group(j.name)
        limit = efforts.get(j.name, np.inf)
        if limit >= URDF_TORQUE_PLACEHOLDER:
            limit = servos.torque_caps[grp]
        j.armature = servos.armature
        j.damping = [servos.damping, 0.0, 0.0]
        act = spec.add_actuator(name=j.name, target=j.name, trntype=mj.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=servos.kp[grp], kv=servos.kv[grp])
        act.forcelimited = mj.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-limit, limit]
    return spec


class OfficialSim:
    """A running MuJoCo simulation of the official iCub, addressed with icubkin's floating ``q``.

    ``tree`` is :func:`icubkin.icub_urdf` (``floating_base=True``) of the same model; ``q`` (38,) is
    its coordinates: base x, y, z [m], yaw, pitch, roll [rad], then the joints in ``tree.joint_names``
    order. Poses are 4x4 in the world frame.
    """

    def __init__(self, name: str = DEFAULT_MODEL, servos: ServoSettings | None = None, contact=None):
        self.mujoco = mj = import_mujoco()
        self.servos = servos or ServoSettings()
        self.spec = official_spec(name, self.servos, contact)
        self.model = self.spec.compile()
        self.data = mj.MjData(self.model)
        self.tree = icub_urdf(name, floating_base=True)
        self.actuated = tuple(self.model.actuator(i).name for i in range(self.model.nu))
        self._cols = np.array([self.tree.joint_names.index(n) for n in self.actuated])
        self._qadr = np.array([self.model.joint(n).qposadr[0] for n in self.actuated])
        self._vadr = np.array([self.model.joint(n).dofadr[0] for n in self.actuated])
        self.sole_geoms = {s: self.model.geom(g).id for s, g in SOLE_GEOMS.items()}
        self.floor = self.model.geom("floor").id
        self.torque_limits = self.model.actuator_forcerange[:, 1].copy()
        self.kp = self.model.actuator_gainprm[:, 0].copy()
        self._renderers: dict = {}

    @property
    def time(self) -> float:
        return float(self.data.time)

    def set_q(self, q) -> None:
        """Put the robot at ``q`` (38,) at rest, servo targets there too (no dynamics)."""
        mj = self.mujoco
        self.data.qpos[:] = qpos_from_q(self.tree, q, self.model)
        self.data.qvel[:] = 0.0
        self.command(np.asarray(q, dtype=float)[self._cols])
        mj.mj_forward(self.model, self.data)

    def q(self) -> np.ndarray:
        """The measured ``q`` (38,)."""
        return q_from_qpos(self.tree, self.data.qpos, self.model)

    def joint_speeds(self) -> np.ndarray:
        """The actuated joints' measured speeds (32,) [rad/s], in :attr:`actuated` order."""
        return self.data.qvel[self._vadr].copy()

    def joint_positions(self) -> np.ndarray:
        """The actuated joints' measured positions (32,) [rad], in :attr:`actuated` order."""
        return self.data.qpos[self._qadr].copy()

    def command(self, q_joints) -> None:
        """Set the servo targets (32,) [rad], in :attr:`actuated` order."""
        self.data.ctrl[:] = q_joints

    def command_q(self, q, feedforward=None) -> None:
        """Set the servo targets from a full ``q`` (38,) (its base part is ignored: nothing drives the base).

        ``feedforward`` (32,) [N m]: a joint torque added to each servo's PD output (the total is
        still clipped to the torque limit), given as the target offset ``tau / kp``.
        """
        target = np.asarray(q, dtype=float)[self._cols]
        if feedforward is not None:
            target = target + np.asarray(feedforward, dtype=float) / self.kp
        self.data.ctrl[:] = target

    def load_torques(self) -> np.ndarray:
        """The joint torques (32,) [N m] that hold the robot's present load: gravity and velocity terms
        minus what the constraints (the floor's contact forces, the joint stops) supply, per actuated
        joint. This is what a robot with foot force-torque sensors computes (the iCub's own
        whole-body dynamics estimator does) to compensate gravity under a known contact load."""
        d = self.data
        return (d.qfrc_bias - d.qfrc_constraint)[self._vadr]

    def step(self, n: int = 1) -> None:
        self.mujoco.mj_step(self.model, self.data, nstep=n)

    def base_height(self) -> float:
        """The height of ``root_link``'s origin above the floor [m]."""
        return float(self.data.qpos[2])

    def com(self) -> np.ndarray:
        """The whole robot's centre of mass (3,) in the world frame [m]."""
        return self.data.subtree_com[self.model.body("root_link").id].copy()

    def sole_pose(self, side: str) -> np.ndarray:
        """The pose (4, 4) of the ``side`` (``"l"``/``"r"``) sole box's centre, world frame."""
        g = self.sole_geoms[side]
        T = np.eye(4)
        T[:3, :3] = self.data.geom_xmat[g].reshape(3, 3)
        T[:3, 3] = self.data.geom_xpos[g]
        return T

    def contacts(self) -> tuple[dict[str, tuple[np.ndarray, np.ndarray]], list[str]]:
        """Floor contacts: ``{side: (points (k, 3), forces (k, 3))}`` of the soles, world frame [m, N]
        (the force the floor exerts on the foot), and the bodies other than the soles touching the floor."""
        mj, m, d = self.mujoco, self.model, self.data
        soles: dict[str, tuple[list, list]] = {s: ([], []) for s in self.sole_geoms}
        others: list[str] = []
        f6 = np.zeros(6)
        by_geom = {g: s for s, g in self.sole_geoms.items()}
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            if self.floor not in (g1, g2):
                continue
            other = g2 if g1 == self.floor else g1
            side = by_geom.get(other)
            if side is None:
                others.append(m.body(m.geom_bodyid[other]).name)
                continue
            mj.mj_contactForce(m, d, i, f6)
            frame = np.asarray(c.frame).reshape(3, 3)  # rows: the contact normal (geom1 -> geom2), tangents
            f = frame.T @ f6[:3]  # on geom2, world frame
            soles[side][0].append(np.array(c.pos))
            soles[side][1].append(f if other == g2 else -f)
        out = {s: (np.array(p).reshape(-1, 3), np.array(f).reshape(-1, 3)) for s, (p, f) in soles.items()}
        return out, sorted(set(others))

    def render(self, width: int = 480, height: int = 360, camera: str = "track") -> np.ndarray:
        """An RGB image (height, width, 3) uint8 from ``camera`` (the tracking camera by default)."""
        from ._backend import gl_backend

        mj = self.mujoco
        if gl_backend() == "disable":
            raise rendering_error()
        r = self._renderers.get((width, height))
        if r is None:
            try:
                r = mj.Renderer(self.model, height, width)
            except Exception as exc:  # noqa: BLE001 (GL failures come as many types)
                raise rendering_error(str(exc).splitlines()[0] if str(exc) else type(exc).__name__) from None
            self._renderers[(width, height)] = r
        r.update_scene(self.data, camera)
        return r.render().copy()

    def close(self) -> None:
        for r in self._renderers.values():
            r.close()
        self._renderers.clear()
