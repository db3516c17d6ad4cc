"""The locator's log, recorded (tests import it; it is no test module)."""


class Log:
    def __init__(self):
        self.lines = []

    def info(self, text):
        self.lines.append(("info", text))

    def warn(self, text):
        self.lines.append(("warn", text))

    def error(self, text):
        self.lines.append(("error", text))

    def warn_throttle(self, period, text):
        self.lines.append(("warn", text))

    def texts(self, level):
        return [t for lv, t in self.lines if lv == level]
