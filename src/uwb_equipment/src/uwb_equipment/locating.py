"""The locator's decisions about located equipment, without ROS.

* :func:`positive_number`, :func:`anchor_table`: the locator's parameters, a bad one replaced;
* :class:`Locating`: the ranges collected, when an anchor is located, whether its new estimate
  replaces the previous one (birs_planner.model.equipment.replaces), which estimates wait to be
  registered and when a failed registration is retried.

Storeys: the locator follows the stack's active storey (:meth:`Locating.follow_storey`, from
/semantic_map) and collects only the ranges of that storey's anchors (AnchorTable.on_storey). A
storey change drops the ranges collected so far (tag positions on the storey left). An estimate is
of the storey it was located on: the markers show those of the active storey, and it is registered
only while the stack is on its storey (the planner server puts it in a room of its active storey).

The node supplies the ROS side: ``make_item(anchor_id, anchor_z, estimate)`` builds the
birs_msgs/Equipment of an estimate, ``better(new, previous)`` -> (bool, why) compares two of them,
``published(item, located)`` publishes a new estimate, ``register(item)`` -> (success, room_id,
message) calls the planner (``register_service``), and ``log`` has ``info``, ``warn``, ``error`` and
``warn_throttle(period, text)``.
"""
from collections import deque
from dataclasses import replace
import math
import threading
import time

from uwb_equipment.anchors import AnchorTable
from uwb_equipment.collector import CollectorParams, RangeCollector
from uwb_equipment.trilateration import LOSSES

#: What a ``tag_position`` of :meth:`Locating.match_waiting` returns for a range to drop.
DROP = object()


def positive_number(value):
    """``value`` as a positive finite float, or None when it is not one."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if number > 0 and math.isfinite(number) else None


def checked_loss(loss, log):
    """The trilateration loss ``~loss`` names, or soft_l1 (logged) when it names none."""
    if loss in LOSSES:
        return loss
    log.error(f"~loss must be one of {', '.join(LOSSES)}, got {loss!r}; using soft_l1")
    return "soft_l1"


def range_collector(min_spacing, min_positions, max_positions, log):
    """A RangeCollector with these CollectorParams, or the defaults' (logged) when they are bad."""
    try:
        return RangeCollector(CollectorParams(min_spacing=min_spacing, min_positions=int(min_positions),
                                              max_positions=int(max_positions)))
    except ValueError as exc:
        log.error(f"bad collector parameters ({exc}); using the defaults")
        return RangeCollector()


def anchor_table(anchors, anchor_heights, default_z, log):
    """Anchor names and heights from ``~anchors``, ``~anchor_heights`` and ``~default_anchor_z``
    ("" = anchors in neither are ignored); a bad source is logged and skipped, the others still count."""
    configured = {}
    for name, kwargs in (("~anchors", {"anchors": anchors}), ("~anchor_heights", {"anchor_heights": anchor_heights})):
        try:
            for anchor_id, info in AnchorTable.from_params(**kwargs).anchors.items():
                old = configured.get(anchor_id)  # a height of ~anchor_heights keeps the file's name and storey
                storey = old.storey if old and info.storey is None else info.storey
                configured[anchor_id] = replace(info, name=info.name or (old.name if old else ""), storey=storey)
        except ValueError as exc:
            log.error(f"ignoring {name}: {exc}")
    default_z = None if default_z == "" else default_z  # "": anchors not configured are ignored
    try:
        return AnchorTable(configured, default_z)
    except ValueError as exc:
        log.error(f"bad ~default_anchor_z ({exc}); using 1.75 m")
        return AnchorTable(configured, 1.75)


class Locating:
    """The collector, the latest estimate of each anchor and the estimates waiting to be registered.

    ``lock`` guards the collector, :attr:`located` and :attr:`pending`: range callbacks, the
    registration timer and a survey share them. ``surveying()`` is True while a survey collects
    (its ranges are located at its end, not as they come). ``now()``: the time in seconds.
    """

    def __init__(self, collector, anchors, make_item, better, published, register, log, loss="soft_l1",
                 f_scale=0.3, register_service="", retry_period=5.0, register_errors=(),
                 surveying=lambda: False, now=time.time, lock=None):
        self.collector, self.anchors = collector, anchors
        self.make_item, self.better, self.published, self.register = make_item, better, published, register
        self.log, self.loss, self.f_scale = log, loss, f_scale
        self.register_service = register_service  # named in the retry warning
        self.retry_period, self.register_errors = retry_period, tuple(register_errors)
        self.surveying, self.now = surveying, now
        self.lock = lock or threading.Lock()
        self.register_lock = threading.Lock()  # one registration round at a time (timer or survey)
        self.located = {}  # anchor id -> Equipment, the latest estimate
        self.located_on = {}  # anchor id -> the storey of its estimate (None: not known, the start storey)
        self.pending = {}  # anchor id -> (Equipment, time of the next registration attempt (None = now), its storey)
        self.storey = None  # the active storey (None: no /semantic_map said yet: the start storey)
        self.start_storey = None  # the storey the stack started on, once known
        self.warned = set()  # one-time warnings already logged
        self.waiting = deque(maxlen=5000)  # (UwbRange, anchor id, anchor z, robot) waiting for the tag's tf

    # -- collecting ----------------------------------------------------------------------------------
    def check_range(self, anchor_id, measured_range):
        """(anchor id, anchor height) of a range to collect, or None when it is dropped (logged)."""
        anchor_id = anchor_id.strip()
        if not anchor_id:
            self.log.warn_throttle(5.0, "dropping a UWB range with an empty anchor_id")
            return None
        if not (math.isfinite(measured_range) and measured_range >= 0.0):
            self.log.warn_throttle(5.0, f"anchor {anchor_id}: dropping invalid range {measured_range}")
            return None
        if not self.anchors.on_storey(anchor_id, self.storey, self.start_storey):
            info = self.anchors.anchors[anchor_id]
            self._warn_once(("storey", anchor_id, self.storey), f"anchor {anchor_id} is on storey "
                            f"{info.storey or self.start_storey or '(the start storey)'}, the stack on "
                            f"{self.storey or '(not known yet)'}: its ranges are ignored")
            return None
        try:
            anchor_z, configured = self.anchors.height(anchor_id)
        except KeyError as exc:
            self._warn_once(("height", anchor_id), f"cannot locate anchor {anchor_id}: {exc.args[0]}")
            return None
        if not configured:
            self._warn_once(("default", anchor_id), f"anchor {anchor_id}: no height configured, "
                                                    f"assuming the default {anchor_z} m")
        return anchor_id, anchor_z

    def _warn_once(self, key, text):
        if key not in self.warned:
            self.warned.add(key)
            self.log.warn(text)

    def wait_for_tf(self, msg, anchor_id, anchor_z, robot):
        """Queue a checked range until the tag's position at its stamp is known."""
        with self.lock:
            self.waiting.append((msg, anchor_id, anchor_z, robot))

    def match_waiting(self, tag_position):
        """Match queued ranges with the tag's position: ``tag_position(msg, anchor_id, robot)`` ->
        (x, y, z), None while it is not known yet (the range waits), or :data:`DROP`. Never raises,
        so the node's timer (and so all locating) stays alive."""
        try:
            self._match_waiting(tag_position)
        except Exception as exc:
            self.log.error(f"processing UWB ranges failed unexpectedly: {exc!r}")

    def _match_waiting(self, tag_position):
        with self.lock:
            queued, self.waiting = list(self.waiting), deque(maxlen=self.waiting.maxlen)
        still_waiting = []
        for msg, anchor_id, anchor_z, robot in queued:
            position = tag_position(msg, anchor_id, robot)
            if position is None:
                still_waiting.append((msg, anchor_id, anchor_z, robot))
            elif position is not DROP:
                self.add_sample(anchor_id, anchor_z, *position, msg.range, robot)
        with self.lock:
            self.waiting.extendleft(reversed(still_waiting))

    def add_sample(self, anchor_id, anchor_z, x, y, z, measured_range, robot):
        """Add one sample; an anchor it makes ready is located (unless a survey runs) and restarts."""
        with self.lock:
            try:
                kept = self.collector.add(anchor_id, x, y, z, measured_range, robot)
            except ValueError as exc:
                self.log.warn_throttle(5.0, f"dropping UWB sample: {exc}")
                return
            if kept and not self.surveying() and self.collector.ready(anchor_id):
                self.locate(anchor_id, anchor_z)
                self.collector.clear(anchor_id)

    def clear(self):
        with self.lock:
            self.collector.clear()

    # -- storeys -------------------------------------------------------------------------------------
    def follow_storey(self, storey, start_storey=""):
        """The stack is on ``storey`` (a /semantic_map's; "" = not said: nothing changes);
        ``start_storey``: the storey it started on when known from before (a respawned locator's
        ~start_storey), else the first storey followed is. True when the active storey changed."""
        if not storey:
            return False
        with self.lock:
            if self.start_storey is None:
                self.start_storey = start_storey or storey
            if storey == self.storey:
                return False
            left, self.storey = self.storey, storey
            dropped = sum(self.collector.count(a) for a in self.collector.anchors()) + len(self.waiting)
            self.collector.clear()  # tag positions of the storey left: never mixed with this one's
            self.waiting.clear()
            waiting = [a for a, (_, _, on) in self.pending.items() if not self._here(on)]
        self.log.info(f"locating on storey {storey}" + (f" (was {left})" if left else "")
                      + (f"; {dropped} range(s) of the storey left dropped" if dropped else "")
                      + (f"; {', '.join(sorted(waiting))} registered when back on their storey" if waiting else ""))
        return True

    def _here(self, storey):
        """Whether an estimate of ``storey`` (None: before any storey was known) is of the active one."""
        return (self.start_storey if storey is None else storey) == (self.storey or self.start_storey)

    def located_here(self):
        """The latest estimates of the active storey's equipment."""
        with self.lock:
            return [item for anchor_id, item in self.located.items() if self._here(self.located_on.get(anchor_id))]

    def locate_heard(self, count):
        """Locate every anchor heard from up to ``count`` positions, then forget all ranges:
        (located Equipment, notes on anchors short of positions or not located)."""
        located, notes = [], []
        with self.lock:
            for anchor_id in self.collector.anchors():
                anchor_z, _ = self.anchors.height(anchor_id)
                n = self.collector.count(anchor_id)
                if n < count:
                    notes.append(f"{anchor_id}: {n} of {count} positions")
                item = self.locate(anchor_id, anchor_z, count)
                if item is None:
                    notes.append(f"{anchor_id}: {self.collector.problem(anchor_id, min(n, count)) or 'not located'}")
                else:
                    located.append(item)
            self.collector.clear()
        return located, notes

    # -- located equipment ---------------------------------------------------------------------------
    def locate(self, anchor_id, anchor_z, count=None):
        """Solve one anchor (lock held); publish and queue it for registration. Equipment or None."""
        try:
            estimate = self.collector.estimate(anchor_id, anchor_z, count, self.loss, self.f_scale)
        except ValueError as exc:
            self.log.warn(f"cannot locate anchor {anchor_id}: {exc}")
            return None
        item = self.make_item(anchor_id, anchor_z, estimate)
        found = describe_estimate(anchor_id, estimate, item.quality)
        previous = self.located.get(anchor_id) if self._here(self.located_on.get(anchor_id)) else None
        if previous is not None:
            better, why = self.better(item, previous)
            if not better:
                self.log.info(f"located {found}; keeping the previous estimate ({why})")
                return previous
        self.log.info(f"located {found}")
        self.located[anchor_id], self.located_on[anchor_id] = item, self.storey
        self.pending[anchor_id] = (item, None, self.storey)
        self.published(item, [self.located[a] for a in self.located if self._here(self.located_on.get(a))])
        return item

    def register_pending(self):
        """Try to register every located item that is due; failures are retried later."""
        with self.register_lock:
            try:
                self._register_due()
            except Exception as exc:  # keep the timer alive whatever the planner answers
                self.log.error(f"registering equipment failed unexpectedly: {exc!r}")

    def _register_due(self):
        with self.lock:
            now = self.now()
            # the planner server puts an item in a room of its active storey: only those of it now
            due = [(anchor_id, item) for anchor_id, (item, when, storey) in self.pending.items()
                   if (when is None or when <= now) and self._here(storey)]
        for anchor_id, item in due:
            try:
                success, room_id, message = self.register(item)
            except self.register_errors as exc:
                self.log.warn_throttle(30.0, f"cannot register {anchor_id} via {self.register_service} ({exc}); "
                                             f"retrying every {self.retry_period:g} s")
                with self.lock:
                    if self.pending.get(anchor_id, (None,))[0] is item:
                        self.pending[anchor_id] = (item, self.now() + self.retry_period, self.pending[anchor_id][2])
                continue
            with self.lock:
                if self.pending.get(anchor_id, (None,))[0] is item:  # not superseded meanwhile
                    del self.pending[anchor_id]
                if success:
                    item.room_id = room_id
            if success:
                self.log.info(f"registered {anchor_id}: {message}")
            else:
                self.log.error(f"the planner refused equipment {anchor_id}: {message}")


def describe_estimate(anchor_id, estimate, quality):
    """'ID at (x, y) m, sd (sx, sy) m (quality), N ranges[ of ROBOTS], residual rms .., condition ..'."""
    fit = estimate.fit
    sx, sy = fit.std_xy
    return (f"{anchor_id} at ({fit.xy[0]:.3f}, {fit.xy[1]:.3f}) m, sd ({sx:.3f}, {sy:.3f}) m ({quality}), "
            f"{fit.n} ranges" + (f" of {', '.join(estimate.robots)}" if estimate.robots else "")
            + f", residual rms {fit.rms:.3f} m, condition {fit.condition:.1f}")
