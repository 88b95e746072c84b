"""Error types of the DEM pipeline: user-facing problems that the CLIs report with exit code 2."""


class DemError(Exception):
    """A problem with the DEM input or the requested region (bad file, no coverage, all void)."""


class PlanError(Exception):
    """A problem with a planning request (start/goal outside the map or not traversable)."""


class NoPathError(PlanError):
    """The A* search finished without reaching the goal."""


class OutputError(Exception):
    """The output directory cannot be used (exists with foreign content, not writable)."""
