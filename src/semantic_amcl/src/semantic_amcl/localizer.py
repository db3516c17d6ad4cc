"""The filter as the amcl node runs it (no ROS in here; the node holds the lock around every call):
:class:`~semantic_amcl.amcl.Amcl` within the limits of the update budget
(:mod:`semantic_amcl.budget`), and the map -> odom that puts the odometry on the estimate.

Storeys (issue 37): the map in use is of one storey (``map_storey``). A pose on a storey whose map
is not in use yet (the storey switch's pose may come before its map is ready) waits for that map
and starts the filter there; the map models of the storey left are dropped (only the active
storey's tables in memory; the range tables of a storey seen before come back from the disk cache)."""
from .initial_pose import restart_covariance
from .transforms import map_to_odom


class Localizer:
    """An Amcl, its UpdateBudget, the map -> odom of the last update and the odometry of the last scan."""

    def __init__(self, amcl, budget):
        self.amcl, self.budget = amcl, budget
        self.map_to_odom = None  # (x, y, yaw) of the last update
        self.last_odom = None
        self.map_storey = None  # the storey of the map in use ("" = a map of no named storey)
        self.pending_pose = None  # (storey, mean, cov) waiting for that storey's map

    def update(self, odom, scan):
        """One scan at odometry pose ``odom`` -> (UpdateResult, converged); converged: this update
        ended a global localization. Raises AmclError or ValueError when the update cannot run."""
        beams, cap = self.budget.limits()
        was_global = self.amcl.localizing_globally
        result = self.amcl.update(odom, scan, max_beams=beams, max_particles=cap)
        self.last_odom = odom
        if result.updated:
            self.map_to_odom = map_to_odom(result.estimate.mean, odom)
        return result, was_global and not self.amcl.localizing_globally

    def initialize(self, mean, cov):
        """An initial pose: the cloud around it and, once there was a scan, the map -> odom that
        shows it at once (amcl waits for the next scan). ValueError for an unusable pose."""
        self.amcl.initialize(mean, cov)
        if self.last_odom is not None:
            self.map_to_odom = map_to_odom(self.amcl.estimate.mean, self.last_odom)

    def use_map_models(self, models, initial_pose, storey=""):
        """Swap in map models built outside the lock (Amcl.build_map_models); with the first map
        and no particles yet, start the filter: ``initial_pose()`` -> (mean, cov, restart pose or
        None). Returns the message to log about the start ("" when there was none) and whether it
        is an error (then the particles are spread over the map instead)."""
        first = not self.amcl.has_map
        self.amcl.use_map_models(models)
        self.map_storey = storey
        if self.pending_pose is not None and self.pending_pose[0] == storey:
            return self.storey_pose(*self.pending_pose)
        if not first or self.amcl.initialized:
            return "", False
        mean, cov, restart = initial_pose()
        if restart is not None:
            mean, cov = restart, restart_covariance(cov)
        try:
            self.amcl.initialize(mean, cov)
        except ValueError as exc:
            self.amcl.global_localization()
            return f"bad initial pose parameters ({exc}); spreading particles over the map instead", True
        return "%d particles around (%.2f, %.2f, %.2f)" % (self.amcl.particles.shape[0], *mean), False

    def storey_pose(self, storey, mean, cov):
        """The robot is at ``mean`` on ``storey`` (a lift ride, a person carried it): start the
        filter there now if that storey's map is in use, else once it is. -> (what to log, error)."""
        if self.map_storey != storey:
            self.pending_pose = (storey, mean, cov)
            return f"waiting for storey {storey}'s map to start at ({mean[0]:.2f}, {mean[1]:.2f})", False
        self.pending_pose = None
        try:
            self.initialize(mean, cov)
        except ValueError as exc:
            return f"storey {storey}: unusable pose ({exc})", True
        return "storey %s: %d particles around (%.2f, %.2f, %.2f)" % (storey, self.amcl.particles.shape[0], *mean), False

    def late_message(self, duration, waited):
        """What to say about an update that took ``duration`` s after its scan waited ``waited`` s
        and that the budget found late (the limits already lowered)."""
        beams, cap = self.budget.limits()
        return ("late: an update took %.3f s and its scan had waited %.3f s (budget %.2f s): now %d beams, "
                "at most %d particles (%d late updates so far)"
                % (duration, waited, self.budget.params.update_time_budget, beams, cap, self.budget.late_updates))
