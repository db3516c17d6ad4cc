"""Write a file so that a crash leaves either the old content or the new, never a mix."""
import contextlib
import errno
import os
import tempfile


class FileInTheWay(NotADirectoryError):
    """A regular file stands where a directory of an output path must be."""

    def __init__(self, blocker, path):
        super().__init__(errno.ENOTDIR, f"{blocker} is a file, not a directory", path)
        self.blocker = blocker

    def __str__(self):
        return self.strerror if self.filename == self.blocker else f"{self.filename}: {self.strerror}"


def file_in_the_way(path):
    """The nearest existing ancestor of ``path`` (or ``path`` itself) when it is not a directory,
    else None: the file that makes ``path`` impossible as a directory."""
    p = os.path.abspath(path)
    while not os.path.lexists(p):
        parent = os.path.dirname(p)
        if parent == p:
            return None
        p = parent
    return None if os.path.isdir(p) else p


def refuse_file_in_the_way(directory, what, path):
    """ValueError ("WHAT PATH: FILE is a file, not a directory") when a regular file stands where
    ``directory`` (the output ``path``'s, or ``path`` itself) must be."""
    blocker = file_in_the_way(directory)
    if blocker is not None:
        raise ValueError(f"{what} {path}: {blocker} is a file, not a directory")


def ensure_directory(directory, mode=0o777):
    """``os.makedirs(directory, exist_ok=True)``; FileInTheWay (an OSError) naming the file when a
    regular file stands on the way, instead of "File exists" or "Not a directory"."""
    blocker = file_in_the_way(directory)
    if blocker is not None:
        raise FileInTheWay(blocker, directory)
    os.makedirs(directory, mode=mode, exist_ok=True)


@contextlib.contextmanager
def replacing(path, mode=0o644, fsync=False):
    """A binary file to write, which replaces ``path`` (``os.replace``) when the block ends without
    an exception; on one the temp file is removed and ``path`` is left as it was.

    ``fsync``: flush the data to disk before the rename (for files that must survive a power cut,
    not only a killed process)."""
    directory = os.path.dirname(os.path.abspath(path))
    try:
        fd, tmp = tempfile.mkstemp(prefix=os.path.basename(path) + ".", suffix=".tmp", dir=directory)
    except OSError:  # only then look for the file in the way: no extra stat on every write
        blocker = file_in_the_way(directory)
        if blocker is not None:
            raise FileInTheWay(blocker, path) from None
        raise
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


def writable_output(path, what):
    """``path`` if a file can be written there; ValueError naming ``what`` otherwise."""
    directory = os.path.dirname(os.path.abspath(path))
    if os.path.isdir(path):
        raise ValueError(f"{what} {path}: is a directory, expected a file name")
    if not os.path.isdir(directory):
        refuse_file_in_the_way(directory, what, path)
        raise ValueError(f"{what} {path}: directory {directory} does not exist")
    if not os.access(directory, os.W_OK):
        raise ValueError(f"{what} {path}: directory {directory} is not writable")
    return path


def writable_directory(path, what):
    """``path`` if it is (or can be made) a writable directory; ValueError naming ``what`` otherwise."""
    if os.path.exists(path) and not os.path.isdir(path):
        raise ValueError(f"{what} {path}: is a file, expected a directory")
    if os.path.isdir(path):
        if not os.access(path, os.W_OK):
            raise ValueError(f"{what} {path}: directory is not writable")
        return path
    writable_output(path, what)  # to be made: its parent must be there and writable
    return path
