"""Curated robots of example-robot-data: named joint groups, effectors, extra locks and a home posture.

Fingers, grippers, heads, wheels and floating bases are locked by the loader already (see
:mod:`pmp_schema.robots.discovery`); a spec locks what else the body schema should not move (legs)
and bends the home posture away from the straight-arm singularity where the URDF's zero is one.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class Spec:
    """How to load one curated robot.

    Attributes:
        urdf: path of the URDF inside example-robot-data's robots directory.
        groups: joint group name -> joint names.
        effectors: frames offered as end effectors, the main one first.
        locked: joints locked besides the loader's defaults.
        home: posture of some joints (rad or m); the others at 0 or mid-range.

    """

    urdf: str
    groups: dict[str, tuple[str, ...]]
    effectors: tuple[str, ...]
    locked: tuple[str, ...] = ()
    home: dict[str, float] = field(default_factory=dict)


def numbered(prefix: str, n: int, suffix: str = "") -> tuple[str, ...]:
    """Joint names ``<prefix>1<suffix>`` ... ``<prefix>n<suffix>``."""
    return tuple(f"{prefix}{i}{suffix}" for i in range(1, n + 1))


ICUB_ARM = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_prosup", "wrist_pitch", "wrist_yaw")
ICUB_LEG = ("hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle_pitch", "ankle_roll")
# Arms forward and elbows bent, the posture from which the paper's reaches start (Fig. 5c).
ICUB_HOME = {
    **{f"{s}_shoulder_pitch": -0.5 for s in "lr"}, **{f"{s}_shoulder_roll": 0.4 for s in "lr"},
    **{f"{s}_elbow": 0.9 for s in "lr"},
}


def _ur(model: str) -> Spec:
    """A Universal Robots arm ("ur3", "ur5", "ur10"): six joints, effector tool0, elbow up."""
    return Spec(
        f"ur_description/urdf/{model}_robot.urdf",
        {"arm": ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                 "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")},
        ("tool0", "ee_link"),
        home={"shoulder_lift_joint": -1.2, "elbow_joint": 1.2},
    )


_BAXTER_ARM = ("s0", "s1", "e0", "e1", "w0", "w1", "w2")
_PR2_ARM = ("shoulder_pan", "shoulder_lift", "upper_arm_roll", "elbow_flex", "forearm_roll", "wrist_flex",
            "wrist_roll")
def _mirrored(right: str, left: str, twist: set[str], **posture: float) -> dict[str, float]:
    """Both arms in one posture, the left mirroring the right: its twist joints' angles negated.

    ``right`` and ``left`` format a joint's short name into the arm's joint name ("right_{}").
    """
    return {**{right.format(j): v for j, v in posture.items()},
            **{left.format(j): -v if j in twist else v for j, v in posture.items()}}


_G1_ARM = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_roll", "wrist_pitch", "wrist_yaw")
_G1_LEG = ("hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle_pitch", "ankle_roll")

SPECS: dict[str, Spec] = {
    "panda": Spec(
        "panda_description/urdf/panda.urdf", {"arm": numbered("panda_joint", 7)}, ("panda_hand_tcp", "panda_hand"),
        locked=("panda_finger_joint1", "panda_finger_joint2"),
        home={"panda_joint4": -1.5, "panda_joint6": 1.5},
    ),
    **{name: _ur(model) for name, model in (("ur", "ur5"), ("ur3", "ur3"), ("ur5", "ur5"), ("ur10", "ur10"))},
    "talos": Spec(
        "talos_data/robots/talos_reduced.urdf",
        {"torso": ("torso_1_joint", "torso_2_joint"), "left_arm": numbered("arm_left_", 7, "_joint"),
         "right_arm": numbered("arm_right_", 7, "_joint")},
        ("gripper_left_base_link", "gripper_right_base_link"),
        locked=(*numbered("leg_left_", 6, "_joint"), *numbered("leg_right_", 6, "_joint"),
                "gripper_left_joint", "gripper_right_joint", "head_1_joint", "head_2_joint"),
        home={"arm_left_4_joint": -1.0, "arm_right_4_joint": -1.0},
    ),
    "baxter": Spec(
        "baxter_description/urdf/baxter.urdf",
        {f"{side}_arm": tuple(f"{side}_{j}" for j in _BAXTER_ARM) for side in ("left", "right")},
        ("left_gripper", "right_gripper"),
        home=_mirrored("right_{}", "left_{}", {"s0", "e0", "w0", "w2"},
                       s0=-0.3, s1=-0.4, e0=0.6, e1=1.5, w0=0.0, w1=0.4, w2=-1.1),
    ),
    "pr2": Spec(
        "pr2_description/urdf/pr2.urdf",
        {"torso": ("torso_lift_joint",), "left_arm": tuple(f"l_{j}_joint" for j in _PR2_ARM),
         "right_arm": tuple(f"r_{j}_joint" for j in _PR2_ARM)},
        ("l_gripper_tool_frame", "r_gripper_tool_frame"),
        # elbows out and bent: the torso, shared by both arms, starts low to have room to rise
        home={"torso_lift_joint": 0.05,
              **_mirrored("r_{}_joint", "l_{}_joint", {"shoulder_pan", "upper_arm_roll", "forearm_roll", "wrist_roll"},
                          shoulder_pan=-0.8, upper_arm_roll=-1.7, elbow_flex=-1.2, wrist_flex=-1.0)},
    ),
    "kinova": Spec(
        "kinova_description/robots/kinova.urdf", {"arm": numbered("j2s6s200_joint_", 6)}, ("j2s6s200_end_effector",),
        home={"j2s6s200_joint_2": 2.9, "j2s6s200_joint_3": 1.3, "j2s6s200_joint_5": 1.4},
    ),
    "z1": Spec(
        "z1_description/urdf/z1.urdf", {"arm": numbered("joint", 6)}, ("gripperMover",), locked=("jointGripper",),
        home={"joint2": 2.2, "joint3": -1.4, "joint4": -0.5, "joint5": 0.8},
    ),
    "xarm": Spec(
        "xarm_description/urdf/xarm7.urdf", {"arm": numbered("joint", 7)}, ("link_eef",), home={"joint4": 1.2},
    ),
    "so_arm": Spec(
        "so_arm_description/urdf/so101.urdf",
        {"arm": ("shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex", "wrist_roll")}, ("gripper_frame_link",),
        locked=("gripper",), home={"shoulder_lift": -0.8, "elbow_flex": 0.8},
    ),
    "g1": Spec(
        "g1_description/urdf/g1_29dof_rev_1_0.urdf",
        {"waist": ("waist_yaw_joint", "waist_roll_joint", "waist_pitch_joint"),
         **{f"{s}_arm": tuple(f"{s}_{j}_joint" for j in _G1_ARM) for s in ("left", "right")}},
        ("left_rubber_hand", "right_rubber_hand"),
        locked=tuple(f"{s}_{j}_joint" for s in ("left", "right") for j in _G1_LEG),
        home={f"{s}_{j}_joint": v for s in ("left", "right") for j, v in (("shoulder_pitch", 0.5), ("elbow", 1.2))},
    ),
    "tiago": Spec(
        "tiago_description/robots/tiago.urdf", {"torso": ("torso_lift_joint",), "arm": numbered("arm_", 7, "_joint")},
        ("hand_tool_link", "arm_tool_link"),
        home={"torso_lift_joint": 0.15, "arm_1_joint": 1.4, "arm_2_joint": 0.3, "arm_4_joint": 1.0},
    ),
    "tiago_dual": Spec(
        "tiago_description/robots/tiago_dual.urdf",
        {"torso": ("torso_lift_joint",), **{f"{s}_arm": numbered(f"arm_{s}_", 7, "_joint") for s in ("left", "right")}},
        ("hand_left_tool_link", "hand_right_tool_link"),
        home={"torso_lift_joint": 0.15, "arm_left_4_joint": 1.5, "arm_right_4_joint": 1.5},
    ),
}
