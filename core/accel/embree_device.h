// The Embree device: one per process in normal use (EmbreeDevice::shared()), created with
// nrlab's thread count and with Embree's error callback installed at creation (as Embree's
// tutorials/minimal/minimal.cpp does), so no Embree failure goes unnoticed.
//
// Embree's headers stay out of this header: RTCDevice is a pointer to the opaque RTCDeviceTy,
// which is declared here.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>

struct RTCDeviceTy;

namespace nrlab {

class EmbreeDevice {
 public:
  /// Creates a device with `threads` build threads (0 means num_threads()); `extra_config`
  /// is appended to Embree's configuration string ("verbose=1", "isa=avx2"). Registers the
  /// component version "embree". Throws InputError when Embree rejects the configuration or
  /// the CPU, InternalError for any other failure, both with Embree's message.
  explicit EmbreeDevice(int threads = 0, const std::string& extra_config = "");
  ~EmbreeDevice();
  EmbreeDevice(const EmbreeDevice&) = delete;
  EmbreeDevice& operator=(const EmbreeDevice&) = delete;

  /// The process-wide device for the current num_threads(). A later call after
  /// set_num_threads() changed the count returns a new device; scenes built on the old one
  /// keep it alive until they are destroyed.
  static std::shared_ptr<EmbreeDevice> shared();

  /// Embree's handle (an RTCDevice).
  RTCDeviceTy* handle() const { return m_device; }
  /// Build threads the device was created with.
  int threads() const { return m_threads; }
  /// The configuration string passed to rtcNewDevice.
  const std::string& config() const { return m_config; }

  /// If Embree reported an error since the last call, clears it and throws: InputError for
  /// out-of-memory and unsupported-CPU errors (the scene or machine), InternalError for
  /// invalid arguments or operations (a bug in nrlab). `what` names the operation.
  void throw_if_error(std::string_view what) const;
  /// Errors Embree reported through the callback since creation (each is also logged).
  size_t error_count() const;
  /// The most recent error message ("" if none).
  std::string last_error() const;
  /// "EmbreeDevice(3.13.5, threads 2, tasking ...)".
  std::string to_string() const;

 private:
  struct ErrorState;
  std::unique_ptr<ErrorState> m_errors;
  RTCDeviceTy* m_device = nullptr;
  int m_threads = 0;
  std::string m_config;
};

}  // namespace nrlab
