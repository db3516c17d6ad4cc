"""Processes and their CPU time from /proc (Linux), for the benches and the fuzzer's hang check.

    table = process_table()            # {pid: Process(parent, cpu_seconds, argv)}
    seconds = tree_cpu_seconds(pid)     # pid and every live descendant
"""
import os
from collections import namedtuple

#: ``cpu_seconds``: user + system time of the process and of its children it has reaped
Process = namedtuple("Process", "parent cpu_seconds argv")


def process_table():
    """{pid: Process} of every process now (one that ends while being read is left out)."""
    tick = os.sysconf("SC_CLK_TCK")
    table = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
            with open(f"/proc/{entry}/cmdline", "rb") as f:
                argv = f.read().decode(errors="replace").split("\0")
        except OSError:
            continue
        table[int(entry)] = Process(int(fields[1]), sum(int(v) for v in fields[11:15]) / tick, argv)
    return table


def children_of(table):
    """{pid: [child pids]} of a process_table()."""
    children = {}
    for pid, process in table.items():
        children.setdefault(process.parent, []).append(pid)
    return children


def tree_cpu_seconds(root_pid, table=None):
    """CPU seconds used by ``root_pid`` and every live descendant (0.0 for a process that is gone)."""
    table = process_table() if table is None else table
    children = children_of(table)
    total, todo = 0.0, [root_pid]
    while todo:
        pid = todo.pop()
        total += table[pid].cpu_seconds if pid in table else 0.0
        todo.extend(children.get(pid, []))
    return total
