#pragma once
// Progress and cancellation for long work. The core reports a fraction in [0, 1] and a short
// status text; the callback returns false to cancel, which makes the work throw brdfmix::Cancelled.
#include <functional>
#include <string>

#include "brdfmix/base/error.h"

namespace brdfmix {

using ProgressCallback = std::function<bool(double fraction, const std::string& status)>;

/// Calls `cb` (if set) and throws Cancelled when it returns false.
inline void report_progress(const ProgressCallback& cb, double fraction, const std::string& status) {
  if (cb && !cb(fraction, status)) throw Cancelled();
}

}  // namespace brdfmix
