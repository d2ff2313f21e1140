import numpy as np
import pytest

from rungait.robot import default_robot

pin = pytest.importorskip("pinocchio")


@pytest.fixture(scope="module")
def model():
    r = default_robot()
    return r, pin.buildModelFromXML(r.to_urdf(), pin.JointModelFreeFlyer())


def test_joint_order_matches(model):
    r, m = model
    assert list(m.names)[2:] == list(r.joint_names)
    assert m.nq == 19 and m.nv == 18


def test_total_mass_and_com(model):
    r, m = model
    data = m.createData()
    assert pin.computeTotalMass(m) == pytest.approx(r.total_mass, abs=1e-12)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = pin.randomConfiguration(m, -np.ones(m.nq), np.ones(m.nq))
        q[3:7] = rng.normal(size=4)
        q[3:7] /= np.linalg.norm(q[3:7])
        c_pin = pin.centerOfMass(m, data, q)
        # internal model: compose the tree by hand
        pin.forwardKinematics(m, data, q)
        c = sum(r.tree.mass[b] * (data.oMi[b + 1].rotation @ r.tree.com[b] + data.oMi[b + 1].translation)
                for b in range(r.tree.n_bodies)) / r.total_mass
        np.testing.assert_allclose(c, c_pin, atol=1e-12)


def test_link_inertias(model):
    r, m = model
    for b in range(r.tree.n_bodies):
        inert = m.inertias[b + 1]
        assert inert.mass == pytest.approx(r.tree.mass[b], abs=1e-12)
        np.testing.assert_allclose(inert.lever, r.tree.com[b], atol=1e-12)
        np.testing.assert_allclose(inert.inertia, r.tree.inertia[b], atol=1e-12)
        np.testing.assert_allclose(m.jointPlacements[b + 1].translation,
                                   r.tree.joint_origin[b] if b else np.zeros(3), atol=1e-15)


def test_every_link_has_an_inertial():
    import xml.etree.ElementTree as ET

    root = ET.fromstring(default_robot().to_urdf())
    links = root.findall("link")
    assert len(links) == 15  # 13 bodies + 2 sole frames
    for link in links:
        mass = link.find("inertial/mass")
        assert mass is not None and float(mass.get("value")) > 0, link.get("name")


def test_sole_frames_under_the_ankles(model):
    r, m = model
    data = m.createData()
    q = pin.neutral(m)
    pin.framesForwardKinematics(m, data, q)
    for side, y in (("l", 0.04), ("r", -0.04)):
        p = data.oMf[m.getFrameId(f"{side}_sole")].translation
        np.testing.assert_allclose(p, [0.0, y, -r.leg_length], atol=1e-15)
