from pathlib import Path

import numpy as np
import pytest

from rungait.errors import ConfigError
from rungait.robot import default_robot, load_robot

ROOT = Path(__file__).resolve().parents[1]


def test_default_robot_is_table1():
    r = default_robot()
    s = r.spec
    assert (s.trunk.length, s.trunk.mass) == (0.28, 1.38)
    assert (s.thigh.length, s.thigh.mass) == (0.14, 0.533)
    assert s.shank.mass == 0.423
    assert s.foot.mass == 0.20
    # trunk + 2 x (thigh + shank + foot + 3 brackets)
    # Table 1 exactly: the brackets come out of the links that carry them (docs/model.md §2)
    assert r.total_mass == pytest.approx(1.38 + 2 * (0.533 + 0.423 + 0.20), abs=1e-12)
    assert r.total_mass == pytest.approx(3.692, abs=1e-12)
    assert len(r.joint_names) == 12 and r.joint_names[0] == "l_hip_yaw" and r.joint_names[-1] == "r_ankle_roll"


def test_packaged_copy_is_the_repo_file():
    from rungait.robot.model import default_robot_path

    assert default_robot_path().read_bytes() == (ROOT / "robots" / "paper_table1.toml").read_bytes()


def test_every_unstated_value_is_an_assumption():
    r = default_robot()
    for key in ("shank.length", "foot.ankle_height", "hip_width", "foot.sole_length", "foot.sole_width",
                "foot.ankle_to_heel", "trunk.depth", "thigh.radius", "joint_limits", "friction_coefficient",
                "foot.contact_time_constant"):
        assert key in r.spec.assumptions, key


def test_foot_inertia_includes_pad_composite():
    r = default_robot()
    b = r.body_names.index("l_foot")
    assert r.tree.mass[b] == pytest.approx(0.20, abs=1e-15)
    # composite CoM lies between the box CoM and the sole pad
    assert -r.ankle_height < r.tree.com[b, 2] < -0.5 * r.ankle_height


def test_right_leg_roll_and_yaw_limits_are_mirrored():
    lo, hi = default_robot().joint_limits()
    np.testing.assert_array_equal(lo[6:][[0, 1, 5]], -hi[:6][[0, 1, 5]])
    np.testing.assert_array_equal(lo[6:][[2, 3, 4]], lo[:6][[2, 3, 4]])


def _bad_robot(tmp_path, old, new):
    text = (ROOT / "robots" / "paper_table1.toml").read_text()
    assert old in text
    p = tmp_path / "bad.toml"
    p.write_text(text.replace(old, new, 1))
    return p


@pytest.mark.parametrize(
    ("old", "new", "needle"),
    [
        ("mass = 1.38 ", "mass = -1.38 ", "trunk.mass"),
        ("length = 0.14                  # [m]  Table 1", "length = 0.0  # zero", "thigh.length"),
        ("knee = [0.05, 2.3]", "knee = [2.3, 0.05]", "knee"),
        ("hip_width = 0.08", "hip_width = 0.08\nhip_widht = 0.08", "hip_widht"),
        ("mass = 0.533", "mass = nan", "thigh.mass"),
        ("contact_time_constant = 0.002", "contact_time_constant = 0.0", "foot.contact_time_constant"),
        ("contact_time_constant = 0.002", "contact_time_constant = 5.0", "foot.contact_time_constant"),
    ],
)
def test_bad_robot_file_names_the_problem(tmp_path, old, new, needle):
    with pytest.raises(ConfigError) as exc:
        load_robot(_bad_robot(tmp_path, old, new))
    assert any(needle in p for p in exc.value.problems), exc.value.problems


def test_all_problems_reported_at_once(tmp_path):
    p = _bad_robot(tmp_path, "mass = 1.38 ", "mass = -1.38 ")
    p.write_text(p.read_text().replace("mass = 0.533", "mass = 0", 1))
    with pytest.raises(ConfigError) as exc:
        load_robot(p)
    assert len(exc.value.problems) == 2
