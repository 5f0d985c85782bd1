"""Start-up: the firmware imports only what it runs (issue 19, docs/performance.md).

filterpy's package ``__init__`` imports all of filterpy and, through ``filterpy.stats``,
``scipy.stats`` and ``scipy.sparse``: half a second of every firmware start for code it
never runs. ``firmware_py.ekf.filterpy_ekf`` loads filterpy's EKF module alone.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np

# What a started firmware must not have imported: they are not used by it.
NOT_USED = ("scipy.stats", "scipy.sparse", "filterpy.stats", "filterpy.kalman.UKF", "filterpy")


def test_the_firmware_process_does_not_import_what_it_does_not_run() -> None:
    # Given a fresh interpreter, when it imports the firmware's program and builds an EKF,
    code = (
        "import sys, firmware_py.app.main\n"
        "from firmware_py.ekf import EkfEstimator\n"
        "EkfEstimator()\n"
        f"print(','.join(m for m in {NOT_USED!r} if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    # then none of filterpy's other modules, scipy.stats or scipy.sparse is loaded
    assert out.stdout.strip() == ""


def test_the_filter_is_filterpys_own_class() -> None:
    # Given filterpy's EKF module loaded alone, then it is filterpy's code: the same
    # methods as the package's class, giving the same results
    from filterpy.kalman import ExtendedKalmanFilter as Packaged

    from firmware_py.ekf.filterpy_ekf import ExtendedKalmanFilter as Alone

    assert Alone.__init__.__code__.co_code == Packaged.__init__.__code__.co_code
    assert Alone.update.__code__.co_code == Packaged.update.__code__.co_code
    alone, packaged = Alone(dim_x=2, dim_z=1), Packaged(dim_x=2, dim_z=1)
    for kf in (alone, packaged):
        kf.F = np.array([[1.0, 0.1], [0.0, 1.0]])
        kf.predict()
        kf.update(np.array([[0.5]]), lambda x: np.array([[1.0, 0.0]]), lambda x: x[:1])
    assert np.array_equal(alone.x, packaged.x) and np.array_equal(alone.P, packaged.P)
    # and its likelihood, which needs filterpy.stats, still works (imported on first use)
    assert alone.log_likelihood == packaged.log_likelihood
