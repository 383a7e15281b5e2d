"""What the robot knows: its own sensors and the estimator that turns them into a belief.

:mod:`.imu` (the gyro, the accelerometer and position fixes, with noise and biases from seeded
streams), :mod:`.attitude` (Mahony's filter with gyro-bias estimation), :mod:`.position`
(no-slip odometry fused with fixes) and :mod:`.estimator` (the built-in estimator of one run).
The MuJoCo single run drives a law from it when ``[sensing] state = "estimated"``
(:mod:`spherebot_mj.sim.closed_loop`).
"""
