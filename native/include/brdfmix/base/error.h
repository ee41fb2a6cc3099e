#pragma once
// Typed errors of the brdfmix core. The library never exits or aborts; every failure is one of
// these, with a message that names the file / index / count involved. The bindings map each type
// to a Python exception (see native/python/module.cpp).
#include <stdexcept>
#include <string>

namespace brdfmix {

/// Base of every brdfmix error.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A file exists but its content is not what the format says (truncated, wrong header, bad shapes).
class FormatError : public Error {
 public:
  using Error::Error;
};

/// The operating system refused (missing file, no permission, disk full, ...).
class IoError : public Error {
 public:
  using Error::Error;
};

/// A caller passed a value outside the documented range (unknown name, bad k, t out of [0, 1], ...).
class InvalidArgument : public Error {
 public:
  using Error::Error;
};

/// Geometry the algorithm cannot handle: too few points, degenerate hull, query outside the hull,
/// disconnected neighbour graph.
class GeometryError : public Error {
 public:
  using Error::Error;
};

/// The progress callback asked to stop.
class Cancelled : public Error {
 public:
  Cancelled() : Error("cancelled") {}
};

}  // namespace brdfmix
