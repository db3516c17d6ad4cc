"""Run an IFC import in a forked child, so a crash in native code cannot take the caller down.

ifcopenshell's geometry kernels are C++. Some malformed files crash them outright: for example
an ``IfcBooleanClippingResult`` that clips itself recurses until the stack overflows (SIGSEGV,
found by ``tests/fuzz_building.py``). In a ROS node that would be a dead node with no message.
Here the child dies instead, and the caller gets a :class:`BuildingError` naming the file.

The child only runs the import: its progress lines and its result come back through a pipe
(pickled), it never logs or touches ROS itself, so the threads a node had when it forked do not
matter. A fork costs milliseconds, and the result of a large model pickles in milliseconds too.
"""
import os
import pickle
import signal
import struct
import threading
import traceback

from birs_planner.model.building import BuildingError

_HEADER = struct.Struct("!Q")


def _send(fd, message):
    data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
    view = memoryview(_HEADER.pack(len(data)) + data)
    while view:
        view = view[os.write(fd, view):]


def _receive(fd):
    """Messages from the child until it closes the pipe (a partial message at a crash is dropped).

    A pipe gives at most 64 kB a read: the buffer grows in place and is cut once per read, so a
    large result (a 12 M cell grid, 25 MB) costs linear time, not a copy of it per read."""
    buffer = bytearray()
    while True:
        chunk = os.read(fd, 1 << 20)
        if not chunk:
            return
        buffer += chunk
        start = 0
        while len(buffer) - start >= _HEADER.size:
            (size,) = _HEADER.unpack_from(buffer, start)
            end = start + _HEADER.size + size
            if len(buffer) < end:
                break
            yield pickle.loads(buffer[start + _HEADER.size:end])
            start = end
        del buffer[:start]


def _signal_name(number):
    try:
        return signal.Signals(number).name
    except ValueError:
        return f"signal {number}"


_fork_lock = threading.Lock()  # one import child at a time per process: forks stay simple


def _fresh_lock_in_child():
    # a child forked while this process held the lock (run() in a run() child: the map
    # server's rasterize_file importing an IFC) must not inherit it locked
    global _fork_lock
    _fork_lock = threading.Lock()


os.register_at_fork(after_in_child=_fresh_lock_in_child)


def run(path, function, progress=None, **kwargs):
    """``function(path, progress=..., **kwargs)`` in a child process; its result, or the
    BuildingError it raised, here. A child killed by a signal becomes a BuildingError naming
    ``path``; any other exception in the child is re-raised here as RuntimeError with its
    traceback (a bug, not bad input)."""
    with _fork_lock:
        read_fd, write_fd = os.pipe()
        pid = os.fork()
        if pid == 0:  # the child: import, report, and leave without running the parent's cleanup
            status = 0
            try:
                os.close(read_fd)
                result = function(path, progress=lambda text: _send(write_fd, ("progress", text)), **kwargs)
                _send(write_fd, ("result", result))
            except BuildingError as exc:
                _send(write_fd, ("error", str(exc)))
            except BaseException:
                try:
                    _send(write_fd, ("bug", traceback.format_exc()))
                except BaseException:
                    status = 3
            finally:
                os._exit(status)
        os.close(write_fd)
        outcome = None
        try:
            with os.fdopen(read_fd, "rb", buffering=0, closefd=True) as pipe:
                for kind, payload in _receive(pipe.fileno()):
                    if kind == "progress":
                        if progress:
                            progress(payload)
                    else:
                        outcome = (kind, payload)
        finally:
            _, status = os.waitpid(pid, 0)
    if outcome is not None and outcome[0] == "result":
        return outcome[1]
    if outcome is not None and outcome[0] == "error":
        raise BuildingError(outcome[1])
    if outcome is not None and outcome[0] == "bug":
        raise RuntimeError(f"{path}: the IFC reader failed:\n{outcome[1]}")
    if os.WIFSIGNALED(status):
        raise BuildingError(f"{path}: the IFC reader crashed ({_signal_name(os.WTERMSIG(status))}) on this file: "
                            "it is malformed in a way the geometry kernel cannot handle (check it with an IFC "
                            "validator, e.g. ifcopenshell.validate)")
    raise BuildingError(f"{path}: the IFC reader ended without a result (exit status {os.WEXITSTATUS(status)})")
