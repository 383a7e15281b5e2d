"""The simulation layer: scenario in, :class:`~.trajectory.Trajectory` out.

* :mod:`.model`: the MJCF model of a scenario (``MjSpec`` from ``models/``);
* :mod:`.ideal`: the paper's and the exact rolling model (scipy ODE);
* :mod:`.closed_loop`: MuJoCo with the controller in ``mjcb_control``, one run;
* :mod:`.engine`: many robots at once for sweeps (``mujoco.batch``), stepped by
  :mod:`.batch_stepper`; :mod:`.batch` is the contract it shares with :mod:`.mjx_engine`;
* :mod:`.hook`: the process-global ``mjcb_control`` slot, one holder at a time;
* :mod:`.diagnostics`: contact forces, slip and friction utilization;
* :mod:`.run`: :data:`MODELS` and one entry point for any of them;
* :mod:`.trajectory`: the recorded run (arrays and metadata, NPZ + JSON).

Submodules are imported lazily: importing this package imports no MuJoCo (the
renderer's GL backend must be chosen before MuJoCo loads).
"""
