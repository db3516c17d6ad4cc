"""Write a file so that a crash leaves either the old content or the new, never a mix."""
import contextlib
import os
import tempfile


@contextlib.contextmanager
def replacing(path, mode=0o644, fsync=False):
    """A binary file to write, which replaces ``path`` (``os.replace``) when the block ends without
    an exception; on one the temp file is removed and ``path`` is left as it was.

    ``fsync``: flush the data to disk before the rename (for files that must survive a power cut,
    not only a killed process)."""
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=os.path.basename(path) + ".", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "wb") as f:
            yield f
            if fsync:
                f.flush()
                os.fsync(f.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_bytes(path, data, mode=0o644, fsync=False):
    """Write ``data`` to a temp file beside ``path``, then ``os.replace`` it over ``path``."""
    with replacing(path, mode, fsync) as f:
        f.write(data)
