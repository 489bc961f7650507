"""Plants: the ideal free-flying camera (pure numpy) and the MuJoCo arms (imported only where used).

The package imports nothing itself: ``vsredund.sim.free_camera`` must not pull in mujoco or pinocchio through
``arm_plant`` or ``mujoco``. ``__all__`` names the modules.
"""

__all__ = ["arm_plant", "free_camera", "mujoco"]
