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
