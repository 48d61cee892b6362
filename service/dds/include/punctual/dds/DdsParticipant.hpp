#pragma once
/// One DDS domain participant with the Punctual QoS profiles loaded, plus the publisher,
/// subscriber and topics the adapters share. RAII: the destructor deletes every contained
/// entity and then the participant explicitly (with DDS Security on, Fast DDS 2.9 crashes
/// at exit otherwise).
///
/// Destroy every writer and reader built on a participant before the participant.
///
/// Profiles: Fast DDS keeps parsed profiles process-wide and the first definition of a name
/// wins, so a process uses one profiles file (several participants may share it). Loading
/// a second file that redefines a profile name throws instead of being ignored silently.

#include <chrono>
#include <memory>
#include <string>

#include <punctual/dds/Names.hpp>

namespace eprosima::fastdds::dds {
class DomainParticipant;
}

namespace punctual {

/// Settings of a participant, validated by the constructor.
struct DdsConfig {
  int domain_id = 0;             ///< DDS domain id, 0..232
  std::string profiles_file;     ///< XML QoS profiles; empty: default_profiles_file()
  std::string participant_profile = dds::kProfileParticipant;  ///< profile in that file
  std::string partition;         ///< DDS partition of all endpoints; empty: default partition
  std::string name = "punctual"; ///< participant name seen in discovery tools
};

/// The profiles file used when DdsConfig::profiles_file is empty: the environment variable
/// FASTRTPS_DEFAULT_PROFILES_FILE if set, else the installed
/// share/punctual/qos/punctual_profiles.xml if it exists, else the source tree's
/// deploy/qos/punctual_profiles.xml.
std::string default_profiles_file();

/// Throws std::invalid_argument naming the field ("dds.domain_id") when malformed.
void validate_config(const DdsConfig& config);

/// A DDS domain participant for the Punctual data space.
class DdsParticipant {
 public:
  /// Loads the profiles file (throws std::runtime_error naming the file when it is missing,
  /// malformed, redefines a profile another file already defined in this process, or lacks
  /// `participant_profile` or a profile of Names.hpp) and creates the participant.
  /// Throws std::invalid_argument naming the field when `config` is malformed.
  explicit DdsParticipant(const DdsConfig& config);
  /// Deletes contained entities, then the participant.
  ~DdsParticipant();
  DdsParticipant(const DdsParticipant&) = delete;
  DdsParticipant& operator=(const DdsParticipant&) = delete;

  /// The settings it was built with (profiles_file resolved).
  const DdsConfig& config() const;
  /// The Fast DDS participant, for tools and tests.
  eprosima::fastdds::dds::DomainParticipant& native();

  /// Internals shared with the writers and readers of this library.
  class Impl;
  /// Access for the writers and readers of this library.
  Impl& impl();

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace punctual
