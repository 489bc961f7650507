"""The edges that write a run down: files (CSV/JSON), figures (matplotlib), Rerun recordings.

The package imports nothing itself (matplotlib and rerun are loaded only by the modules that draw or record).
``__all__`` names the modules.
"""

__all__ = ["display", "files", "joint_plots", "plots", "rerun", "rerun_web"]
