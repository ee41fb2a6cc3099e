"""brdfmix's exception types (raised by the native core and by the Python layer alike).

BrdfmixError            base of all
  FormatError           a file's content is not what its format says
  BrdfmixIOError        the operating system refused (missing file, permissions, ...)
  InvalidArgument       a value outside its documented range (unknown name, bad resolution, ...)
  GeometryError         degenerate geometry (too few points, outside the hull, disconnected graph)
  Cancelled             a progress callback asked to stop
"""

from .native import native

BrdfmixError = native.BrdfmixError
FormatError = native.FormatError
BrdfmixIOError = native.BrdfmixIOError
InvalidArgument = native.InvalidArgument
GeometryError = native.GeometryError
Cancelled = native.Cancelled

# Messages that name the caller's knob. The same parameter has a different name in each front end:
# `extrapolate=True` in the Python API, `--extrapolate` on the command line, a field in the panel. A
# message that tells the caller what to set is built with `argument_error`: the template holds KNOB
# where the parameter goes, str(exc) is the Python API's wording, and exc.knob keeps what a front end
# needs to say it in its own words (`worded`: the CLI passes its flags, the panel its field names).
KNOB = "{knob}"


def argument_error(template, name, value=None, cls=None):
    """An exception (InvalidArgument unless `cls`) whose message names the parameter `name`, set to
    `value` (a string as the caller would type it, e.g. "True", or None for the parameter itself), at
    KNOB in `template`:  argument_error(f"t is {t}; pass {KNOB} to go beyond", "extrapolate", "True")."""
    exc = (cls or InvalidArgument)(template.replace(KNOB, name if value is None else f"{name}={value}"))
    exc.knob = (name, value, template)
    return exc


def worded(exc, words):
    """str(exc), with the parameter it names (if built by argument_error) in a front end's words:
    `words(name, value)` returns the front end's spelling, or None to keep the API's."""
    knob = getattr(exc, "knob", None)
    word = words(knob[0], knob[1]) if knob else None
    return str(exc) if word is None else knob[2].replace(KNOB, word)
