"""Opening an IFC file (cheap checks first, precise messages, a known exporter defect repaired),
and naming the entity the reader was on when a malformed one breaks it (:func:`describe_current`)."""
import os
import re
import threading

from birs_planner.model.building import BuildingError

SUPPORTED_SCHEMAS = ("IFC2X3", "IFC4", "IFC4X1", "IFC4X2", "IFC4X3")

_VALID_ESCAPE = re.compile(r"\\\\|\\X\\[0-9A-Fa-f]{2}|\\X[024]\\|\\S\\.|\\P[A-I]?\\|\\")


def _repair_escapes(text):
    """Double lone backslashes inside STEP strings (some exporters write them raw)."""
    count = 0

    def fix(m):
        nonlocal count
        if m.group(0) == "\\":
            count += 1
            return "\\\\"
        return m.group(0)
    return _VALID_ESCAPE.sub(fix, text), count


def _check_step_file(path):
    """Cheap checks with precise messages before handing the file to ifcopenshell."""
    if not os.path.exists(path):
        raise BuildingError(f"{path}: no such file")
    if os.path.isdir(path):
        raise BuildingError(f"{path}: is a directory, expected an IFC file")
    size = os.path.getsize(path)
    if size == 0:
        raise BuildingError(f"{path}: empty file, expected an IFC (ISO-10303-21) file")
    with open(path, "rb") as f:
        head = f.read(4096)
        f.seek(max(0, size - 4096))
        tail = f.read()
    if not head.lstrip(b"\xef\xbb\xbf \t\r\n").startswith(b"ISO-10303-21;"):
        raise BuildingError(f"{path}: not an IFC file (no ISO-10303-21 header; IFC-XML and IFC-ZIP "
                            "are not supported)")
    if b"END-ISO-10303-21;" not in tail:
        raise BuildingError(f"{path}: truncated IFC file (no END-ISO-10303-21; trailer)")
    m = re.search(rb"FILE_SCHEMA\s*\(\s*\(\s*'([^']*)'", head)
    if not m:
        raise BuildingError(f"{path}: malformed IFC header (no FILE_SCHEMA)")
    schema = m.group(1).decode("ascii", "replace").upper()
    if not schema.startswith(SUPPORTED_SCHEMAS):
        raise BuildingError(f"{path}: unsupported schema {schema!r} (supported: IFC2X3, IFC4, IFC4X3)")
    return schema


def open_ifc(path):
    """Open with ifcopenshell; returns (file, warnings). BuildingError on any failure.

    ifcopenshell skips entities it cannot parse and only logs them, so a file whose parse
    logged errors is rejected here rather than imported with pieces missing.
    """
    import ifcopenshell
    _check_step_file(path)
    warnings = []
    model, errors = _quiet_open(ifcopenshell.open, path)
    if model is None and any("Unexpected" in e or "Syntax" in e for e in errors):
        # Second chance for a known exporter defect: raw backslashes inside strings.
        with open(path, "r", encoding="utf-8", errors="surrogateescape") as f:
            text, fixed = _repair_escapes(f.read())
        if fixed:
            repaired, repaired_errors = _quiet_open(ifcopenshell.file.from_string, text)
            if repaired is not None and not repaired_errors:
                warnings.append(f"{path}: repaired {fixed} invalid backslash escape(s) in strings")
                return repaired, warnings
    if errors:
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        raise BuildingError(f"{path}: malformed IFC file: {_with_line(path, errors[0])}{more}")
    return model, warnings


def _quiet_open(opener, arg):
    """(model or None, [error lines from ifcopenshell's log]).

    A failed ifcopenshell.file leaves a half-built object whose destructor prints a
    traceback; it is collected here with that silenced.
    """
    import gc
    import sys
    import ifcopenshell
    ifcopenshell.get_log()  # reading the log empties it
    hook = sys.unraisablehook
    sys.unraisablehook = lambda *_: None
    try:
        try:
            model, failure = opener(arg), None
        except Exception as exc:  # ifcopenshell raises its own Error/RuntimeError types
            model, failure = None, str(exc) or type(exc).__name__
        gc.collect()
    finally:
        sys.unraisablehook = hook
    errors = [re.sub(r"^\[Error\] \[[^\]]*\] ", "", ln).strip()
              for ln in ifcopenshell.get_log().splitlines() if "[Error]" in ln]
    if model is None and not errors:
        errors = [failure]
    return model, errors


def _with_line(path, message):
    """Turn ifcopenshell's 'at offset N' into 'line L' for people."""
    m = re.search(r"at offset (\d+)", message)
    if not m:
        return message
    try:
        with open(path, "rb") as f:
            line = f.read(int(m.group(1))).count(b"\n") + 1
    except OSError:
        return message
    return f"line {line}: " + message[:m.start()].rstrip()


#: The entity being read, for the message when a malformed one breaks the reader.
CURRENT = threading.local()


def reading(entities):
    """``entities``, each noted as the one being read while the loop body runs."""
    for entity in entities:
        CURRENT.entity = entity
        yield entity


def _entity_line(path, entity_id):
    """Line number of ``#id=`` in the file (only computed for an error message)."""
    pattern = re.compile(rb"^\s*#%d\s*=" % entity_id)
    try:
        with open(path, "rb") as f:
            for number, line in enumerate(f, 1):
                if pattern.match(line):
                    return number
    except OSError:
        pass
    return None


def describe_current(path):
    entity = getattr(CURRENT, "entity", None)
    if entity is None:
        return "the model"
    try:
        entity_id, ifc_class = entity.id(), entity.is_a()
    except Exception:
        return "an entity"
    line = _entity_line(path, entity_id)
    return (f"line {line}: " if line else "") + f"#{entity_id} {ifc_class} (or an entity it references)"

