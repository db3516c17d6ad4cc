"""The merger's log, recorded (tests import it; it is no test module)."""


class Log:
    def __init__(self):
        self.lines = []

    def _add(self, level, fmt, *args):
        self.lines.append((level, fmt % args))

    def info(self, fmt, *args):
        self._add("info", fmt, *args)

    def warn(self, fmt, *args):
        self._add("warn", fmt, *args)

    def error(self, fmt, *args):
        self._add("error", fmt, *args)

    def texts(self, level):
        return [t for lv, t in self.lines if lv == level]
