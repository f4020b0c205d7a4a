#include "core/accel/embree_device.h"

#include <mutex>

#include <embree3/rtcore.h>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/log.h"
#include "core/base/parallel.h"
#include "core/base/version.h"

namespace nrlab {

namespace {

const char* error_name(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE:
      return "RTC_ERROR_NONE";
    case RTC_ERROR_UNKNOWN:
      return "RTC_ERROR_UNKNOWN";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "RTC_ERROR_INVALID_ARGUMENT";
    case RTC_ERROR_INVALID_OPERATION:
      return "RTC_ERROR_INVALID_OPERATION";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "RTC_ERROR_OUT_OF_MEMORY";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "RTC_ERROR_UNSUPPORTED_CPU";
    case RTC_ERROR_CANCELLED:
      return "RTC_ERROR_CANCELLED";
  }
  return "RTC_ERROR_?";
}

/// The user's scene or machine (too large, unsupported CPU) versus nrlab misusing the API.
[[noreturn]] void throw_embree_error(RTCError code, const std::string& message) {
  if (code == RTC_ERROR_OUT_OF_MEMORY || code == RTC_ERROR_UNSUPPORTED_CPU)
    throw InputError(SourceLocation{"embree"}, message);
  throw InternalError(message);
}

}  // namespace

struct EmbreeDevice::ErrorState {
  mutable std::mutex mutex;
  RTCError pending_code = RTC_ERROR_NONE;  ///< first error since the last throw_if_error()
  std::string pending_message;
  std::string last_message;
  size_t count = 0;

  /// Embree's error callback; may run on any thread, so it only records and logs (throwing
  /// through Embree's C frames would be undefined behaviour).
  static void callback(void* user, RTCError code, const char* str) {
    auto* self = static_cast<ErrorState*>(user);
    std::string message = format("{}: {}", error_name(code), str ? str : "(no message)");
    {
      std::lock_guard lock(self->mutex);
      ++self->count;
      self->last_message = message;
      if (self->pending_code == RTC_ERROR_NONE) {
        self->pending_code = code;
        self->pending_message = message;
      }
    }
    log_error("Embree error {}", message);
  }
};

EmbreeDevice::EmbreeDevice(int threads, const std::string& extra_config)
    : m_errors(std::make_unique<ErrorState>()), m_threads(threads > 0 ? threads : num_threads()) {
  m_config = format("threads={}", m_threads);
  if (!extra_config.empty()) m_config += "," + extra_config;
  m_device = rtcNewDevice(m_config.c_str());
  if (!m_device) {
    // rtcNewDevice reports through the per-thread error of the null device. Its input is the
    // configuration (thread count, extra options) and the CPU: the user's side.
    RTCError code = rtcGetDeviceError(nullptr);
    throw InputError(SourceLocation{"embree"},
                     format("rtcNewDevice(\"{}\") failed: {}", m_config, error_name(code)));
  }
  rtcSetDeviceErrorFunction(m_device, &ErrorState::callback, m_errors.get());
  register_component_version("embree", RTC_VERSION_STRING);
  log_debug("{}", to_string());
}

EmbreeDevice::~EmbreeDevice() {
  if (m_device) rtcReleaseDevice(m_device);
}

std::shared_ptr<EmbreeDevice> EmbreeDevice::shared() {
  static std::mutex mutex;
  static std::shared_ptr<EmbreeDevice> device;
  static std::once_flag hook_once;
  // Drop the shared device as soon as the thread count changes, so that a device with the
  // old count does not linger (Embree's TBB tasking limits all devices' build threads).
  std::call_once(hook_once, [] {
    add_thread_count_hook("embree", [](int n) {
      std::lock_guard lock(mutex);
      if (device && device->threads() != n) device.reset();
    });
  });
  std::lock_guard lock(mutex);
  if (!device || device->threads() != num_threads())
    device = std::make_shared<EmbreeDevice>(num_threads());
  return device;
}

void EmbreeDevice::throw_if_error(std::string_view what) const {
  RTCError code;
  std::string message;
  {
    std::lock_guard lock(m_errors->mutex);
    code = m_errors->pending_code;
    message = m_errors->pending_message;
    m_errors->pending_code = RTC_ERROR_NONE;
    m_errors->pending_message.clear();
  }
  // Embree also keeps the code (per thread); reading it clears it, and catches an error that
  // bypassed the callback.
  RTCError device_code = rtcGetDeviceError(m_device);
  if (code == RTC_ERROR_NONE) {
    if (device_code == RTC_ERROR_NONE) return;
    code = device_code;
    message = error_name(code);
  }
  throw_embree_error(code, format("Embree failed while {}: {}", what, message));
}

size_t EmbreeDevice::error_count() const {
  std::lock_guard lock(m_errors->mutex);
  return m_errors->count;
}

std::string EmbreeDevice::last_error() const {
  std::lock_guard lock(m_errors->mutex);
  return m_errors->last_message;
}

std::string EmbreeDevice::to_string() const {
  ssize_t tasking = rtcGetDeviceProperty(m_device, RTC_DEVICE_PROPERTY_TASKING_SYSTEM);
  const char* tasking_name = tasking == 0 ? "internal" : (tasking == 1 ? "TBB" : "PPL");
  return format("EmbreeDevice({}, threads {}, tasking {}, config \"{}\")", RTC_VERSION_STRING,
                m_threads, tasking_name, m_config);
}

}  // namespace nrlab
