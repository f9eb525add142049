"""The batched numpy forward kinematics of the LWR is MuJoCo's mj_kinematics."""

import numpy as np

from sim_backend.workspace.lwr_ik import _default_lwr


def test_positions_match_mujoco_pose_over_random_joints():
    kin = _default_lwr()
    q = np.random.default_rng(3).uniform(-2 * np.pi, 2 * np.pi, (500, 6))
    expected = np.array([kin.pose(qi)[0] for qi in q])
    np.testing.assert_allclose(kin.positions(q), expected, rtol=0, atol=1e-12)


def test_positions_of_the_paper_pose_is_its_pose():
    kin = _default_lwr()
    np.testing.assert_allclose(kin.positions(kin.paper_pose[None])[0], kin.pose(kin.paper_pose)[0],
                               rtol=0, atol=1e-12)
