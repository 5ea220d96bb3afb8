#pragma once
// Embree device errors are surfaced, never swallowed (conventions.md section 11): the callback
// records the first error and the code that triggered it throws. Shared by the renderer and the
// snapshot renderer.
#include <embree3/rtcore.h>

#include <mutex>
#include <string>

namespace aquatof::embree {

struct DeviceErrors {
  std::mutex mutex;
  std::string first;
};

inline void ErrorCallback(void* user, RTCError code, const char* message) {
  if (code == RTC_ERROR_NONE) return;
  auto* errors = static_cast<DeviceErrors*>(user);
  std::lock_guard<std::mutex> lock(errors->mutex);
  if (errors->first.empty())
    errors->first = std::string("Embree error: ") + (message ? message : "");
}

}  // namespace aquatof::embree
