"""The merger's /diagnostics: per robot the scans merged and skipped so far."""
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue


def scan_diagnostics(node_name, robots, scans, stamp):
    """A DiagnosticArray with one status per robot ("" = the lone one) of ``scans``
    (bim_map_merge.scan_intake.ScanCounts), for rqt_runtime_monitor and the tests' rate checks."""
    array = DiagnosticArray()
    array.header.stamp = stamp
    for robot in robots or [""]:
        merged, skipped = scans.of(robot)
        array.status.append(DiagnosticStatus(
            level=DiagnosticStatus.OK, name=f"{node_name}: scans" + (f" of {robot}" if robot else ""),
            hardware_id=robot, message=f"{merged} merged, {skipped} skipped",
            values=[KeyValue("merged", str(merged)), KeyValue("skipped", str(skipped))]))
    return array
