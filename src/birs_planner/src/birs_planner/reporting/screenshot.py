"""Off-screen rviz: a virtual X display (Xvfb), rviz on Mesa software rendering, PNG captures.

A capture is checked before it is kept: when rviz could not render (no OpenGL, a crashed
render thread, a window that never mapped) the frame is black or a single flat colour, and
:class:`ScreenshotError` is raised instead of saving an empty picture.
"""
import os
import shutil
import subprocess
import tempfile
import time

import numpy as np


class ScreenshotError(Exception):
    pass


def free_display(start=90):
    for n in range(start, start + 100):
        if not os.path.exists(f"/tmp/.X{n}-lock") and not os.path.exists(f"/tmp/.X11-unix/X{n}"):
            return n
    raise ScreenshotError("no free X display number between :%d and :%d" % (start, start + 99))


def require(tool, package):
    if shutil.which(tool) is None:
        raise ScreenshotError(f"'{tool}' not found: install Debian's {package} (make setup does)")


def screenshot_config(config, path, x=0, width=1400, height=800, follow_across_m=None, frame="base_link",
                      scale=None):
    """Write at ``path`` a copy of the rviz ``config`` for screenshots: no side panels (the whole
    ``width`` px window placed at ``x`` is the view; ``scale`` px/m, default the config's) and,
    with ``follow_across_m``, a view that follows ``frame`` from above, north up, that many
    metres across. Returns ``path``."""
    import yaml
    with open(config) as f:
        data = yaml.safe_load(f)
    view = data["Visualization Manager"]["Views"]["Current"]
    if scale:
        view["Scale"] = float(scale)
    if follow_across_m:
        view.update({"Class": "rviz/TopDownOrtho", "Name": "Follow the robot", "Target Frame": frame,
                     "X": 0, "Y": 0, "Angle": 0, "Scale": float(width) / float(follow_across_m)})
    data["Window Geometry"] = {"Height": int(height), "Width": int(width), "X": int(x), "Y": 0,
                               "Hide Left Dock": True, "Hide Right Dock": True}
    data["Panels"] = []
    with open(path, "w") as f:
        yaml.safe_dump(data, f, default_flow_style=False)
    return path


class OffscreenRviz:
    """Starts Xvfb and rviz; :meth:`capture` saves checked PNGs; :meth:`close` stops both.

    rviz runs on a copy of ``config`` without side panels (:func:`screenshot_config`), at
    ``overview_scale`` px/m when given.
    ``follow_width`` > 0 adds a second rviz window of that width right of the first, whose view
    follows the robot about ``follow_across_m`` metres across: each capture then holds the
    overview and the close-up side by side."""

    def __init__(self, config, width=1400, height=800, log_dir=None, startup_timeout=60.0, follow_width=0,
                 follow_across_m=15.0, overview_scale=None):
        require("Xvfb", "xvfb")
        require("import", "imagemagick")
        require("rviz", "rviz")
        if not os.path.isfile(config):
            raise ScreenshotError(f"{config}: rviz config not found")
        self.display = f":{free_display()}"
        self.log_dir = log_dir or tempfile.mkdtemp(prefix="birs_rviz_")
        os.makedirs(self.log_dir, exist_ok=True)
        self.env = dict(os.environ, DISPLAY=self.display, LIBGL_ALWAYS_SOFTWARE="1", QT_X11_NO_MITSHM="1")
        total = width + max(0, int(follow_width))
        self.xvfb = subprocess.Popen(["Xvfb", self.display, "-screen", "0", f"{total}x{height}x24", "-nolisten", "tcp"],
                                     stdout=subprocess.DEVNULL, stderr=open(os.path.join(self.log_dir, "xvfb.log"), "w"))
        self._wait_for(lambda: os.path.exists(f"/tmp/.X11-unix/X{self.display[1:]}"), 10.0, "Xvfb did not start")
        configs = [(screenshot_config(config, os.path.join(self.log_dir, "overview.rviz"), 0, width, height,
                                      scale=overview_scale), "rviz.log")]
        if follow_width > 0:
            follow = screenshot_config(config, os.path.join(self.log_dir, "follow.rviz"), width, int(follow_width),
                                       height, follow_across_m)
            configs.append((follow, "rviz_follow.log"))
        self.viewers = [subprocess.Popen(["rviz", "-d", path], env=self.env,
                                         stdout=open(os.path.join(self.log_dir, log), "w"), stderr=subprocess.STDOUT)
                        for path, log in configs]
        self.startup_timeout = startup_timeout

    def _wait_for(self, predicate, timeout, error):
        deadline = time.time() + timeout
        while time.time() < deadline:
            if predicate():
                return
            time.sleep(0.2)
        self.close()
        raise ScreenshotError(error)

    def alive(self):
        return all(v.poll() is None for v in self.viewers) and self.xvfb.poll() is None

    def grab(self):
        """The screen as an (H, W, 3) uint8 array."""
        from PIL import Image
        fd, tmp = tempfile.mkstemp(suffix=".png")
        os.close(fd)
        try:
            r = subprocess.run(["import", "-display", self.display, "-window", "root", tmp], capture_output=True,
                               text=True, timeout=30)
            if r.returncode != 0:
                raise ScreenshotError(f"screen capture failed: {r.stderr.strip() or r.returncode}")
            with Image.open(tmp) as im:
                return np.asarray(im.convert("RGB"))
        finally:
            os.unlink(tmp)

    def wait_until_rendering(self):
        """Block until rviz draws something that is not blank (or fail after startup_timeout)."""
        deadline = time.time() + self.startup_timeout
        problem = "rviz did not start"
        while time.time() < deadline:
            if not self.alive():
                codes = [v.poll() for v in self.viewers]
                raise ScreenshotError(f"rviz exited (codes {codes}); see {self.log_dir}/rviz*.log")
            problem = blank_reason(self.grab())
            if problem is None:
                return
            time.sleep(1.0)
        raise ScreenshotError(f"rviz is not rendering after {self.startup_timeout:.0f} s: {problem}")

    def capture(self, path):
        """Save a checked PNG at ``path`` (atomically); raises ScreenshotError on a blank frame."""
        from PIL import Image
        if not self.alive():
            raise ScreenshotError(f"rviz is not running; see {self.log_dir}/rviz.log")
        image = self.grab()
        problem = blank_reason(image)
        if problem is not None:
            raise ScreenshotError(f"not saving {path}: {problem}")
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        tmp = path + ".tmp.png"
        Image.fromarray(image).save(tmp)
        os.replace(tmp, path)
        return path

    def close(self):
        for proc in (*getattr(self, "viewers", ()), getattr(self, "xvfb", None)):
            if proc is not None and proc.poll() is None:
                proc.terminate()
                try:
                    proc.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    proc.kill()


def blank_reason(image, min_detail=0.01):
    """Why an (H, W, 3) frame is blank, or None when it shows something.

    Blank = (almost) black, or more than (1 - min_detail) of the pixels share one colour.
    """
    img = np.asarray(image)
    if img.size == 0:
        return "empty image"
    if img.max() < 16:
        return "the frame is black (rviz could not render: no OpenGL?)"
    flat = img.reshape(-1, img.shape[-1]).astype(np.int32)
    packed = (flat[:, 0] << 16) | (flat[:, 1] << 8) | flat[:, 2]
    values, counts = np.unique(packed, return_counts=True)
    share = counts.max() / packed.size
    if share > 1.0 - min_detail:
        c = int(values[counts.argmax()])
        return f"the frame is a single colour ({c >> 16}, {(c >> 8) & 255}, {c & 255}) over {share:.1%} of it"
    return None
