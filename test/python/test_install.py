"""The msp that is imported is the one under test: the build's, the installed prefix's or the .deb's.

MSP_EXPECT_MODULE_DIR names the folder msp must come from (CTest sets the
build's; scripts/check-install.sh the prefix's and /usr/lib/python3/dist-packages/msp).
"""

import os

import numpy as np

import msp


def test_msp_is_imported_from_the_expected_folder():
    expected = os.environ.get("MSP_EXPECT_MODULE_DIR")
    assert expected, "MSP_EXPECT_MODULE_DIR is not set (CTest and scripts/check-install.sh set it)"
    expected = os.path.abspath(expected)
    assert os.path.dirname(os.path.abspath(msp.__file__)) == expected
    assert os.path.dirname(os.path.abspath(msp._msp.__file__)) == expected


def test_the_imported_module_works():
    env = msp.make("CartPole-v1")
    obs, _ = env.reset(seed=0)
    assert obs.dtype == np.float64 and env.observation_space.contains(obs)
    assert env.step(1)[1] == 1.0
    vec = msp.vector.make("acrobot", 4, seed=0, num_threads=2)
    vec.reset()
    assert vec.step(np.ones(4, dtype=np.int64))[0].shape == (4, 6)
    assert msp.__version__.count(".") == 2
