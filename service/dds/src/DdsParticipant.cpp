#include <punctual/dds/DdsParticipant.hpp>

#include <cstdlib>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <tinyxml2.h>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>

#include "ParticipantImpl.hpp"

namespace punctual {

namespace fdds = eprosima::fastdds::dds;

namespace {

bool readable(const std::string& path) {
  std::ifstream in(path);
  return in.good();
}

// The profile names a Fast DDS XML file defines, read without registering anything.
// Throws std::runtime_error naming the file when it cannot be read or parsed.
std::set<std::string> profile_names(const std::string& path, const char* field) {
  if (!readable(path)) {
    throw std::runtime_error(std::string(field) + ": cannot read QoS profiles file '" + path + "'");
  }
  tinyxml2::XMLDocument doc;
  if (doc.LoadFile(path.c_str()) != tinyxml2::XML_SUCCESS) {
    throw std::runtime_error(std::string(field) + ": QoS profiles file '" + path +
                             "' is not well-formed XML: " + doc.ErrorStr());
  }
  std::set<std::string> names;
  const tinyxml2::XMLElement* root = doc.RootElement();
  const tinyxml2::XMLElement* profiles = root == nullptr ? nullptr
                                         : std::string(root->Name()) == "profiles"
                                             ? root
                                             : root->FirstChildElement("profiles");
  for (const tinyxml2::XMLElement* e = profiles == nullptr ? nullptr : profiles->FirstChildElement();
       e != nullptr; e = e->NextSiblingElement()) {
    if (const char* name = e->Attribute("profile_name")) names.insert(name);
  }
  return names;
}

// Fast DDS keeps every profile it has parsed in one process-wide manager, and the first
// definition of a name wins: a second file redefining a name would be ignored silently.
// This registry loads each file once and refuses such a redefinition loudly.
class ProfileRegistry {
 public:
  static ProfileRegistry& instance() {
    static ProfileRegistry registry;
    return registry;
  }

  // Loads `path` (once) and returns the profile names it defines.
  std::set<std::string> load(const std::string& path) {
    std::lock_guard<std::mutex> lock(mutex_);
    absorb_fastdds_defaults();
    auto it = files_.find(path);
    if (it != files_.end()) return it->second;
    std::set<std::string> names = profile_names(path, "dds.profiles_file");
    for (const std::string& name : names) {
      auto owner = owner_.find(name);
      if (owner != owner_.end()) {
        throw std::runtime_error("dds.profiles_file: profile '" + name + "' in '" + path +
                                 "' is already defined by '" + owner->second +
                                 "' in this process (Fast DDS would keep the first definition)");
      }
    }
    if (fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(path) !=
        ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("dds.profiles_file: Fast DDS could not load the QoS profiles in '" +
                               path + "'");
    }
    add(path, names);
    return names;
  }

 private:
  // Fast DDS loads FASTRTPS_DEFAULT_PROFILES_FILE and ./DEFAULT_FASTRTPS_PROFILES.xml on its
  // own when the first participant is created; do it now and record what they define.
  void absorb_fastdds_defaults() {
    if (defaults_absorbed_) return;
    defaults_absorbed_ = true;
    const char* env = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE");
    std::vector<std::pair<std::string, const char*>> defaults;
    if (env != nullptr && *env != '\0') {
      defaults.emplace_back(env, "FASTRTPS_DEFAULT_PROFILES_FILE");
    }
    if (readable("DEFAULT_FASTRTPS_PROFILES.xml")) {
      defaults.emplace_back("DEFAULT_FASTRTPS_PROFILES.xml", "DEFAULT_FASTRTPS_PROFILES.xml");
    }
    for (const auto& [file, field] : defaults) add(file, profile_names(file, field));
    if (fdds::DomainParticipantFactory::get_instance()->load_profiles() !=
        ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("dds: Fast DDS could not load its default profiles file (" +
                               std::string(env != nullptr ? env : "DEFAULT_FASTRTPS_PROFILES.xml") +
                               ")");
    }
  }

  void add(const std::string& file, const std::set<std::string>& names) {
    files_[file] = names;
    for (const std::string& name : names) owner_.emplace(name, file);
  }

  std::mutex mutex_;
  bool defaults_absorbed_ = false;
  std::map<std::string, std::set<std::string>> files_;  // file -> names it defines
  std::map<std::string, std::string> owner_;            // name -> first file defining it
};

}  // namespace

std::string default_profiles_file() {
  if (const char* env = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE"); env != nullptr && *env) {
    return env;
  }
  if (readable(PUNCTUAL_QOS_INSTALL_FILE)) return PUNCTUAL_QOS_INSTALL_FILE;
  return PUNCTUAL_QOS_SOURCE_FILE;
}

void validate_config(const DdsConfig& config) {
  // 232 is the largest domain id whose well-known ports fit in 16 bits.
  if (config.domain_id < 0 || config.domain_id > 232) {
    throw std::invalid_argument("dds.domain_id: must be within 0..232, got " +
                                std::to_string(config.domain_id));
  }
  if (config.participant_profile.empty()) {
    throw std::invalid_argument("dds.participant_profile: must not be empty");
  }
  if (config.name.empty()) {
    throw std::invalid_argument("dds.name: must not be empty");
  }
}

DdsParticipant::Impl::Impl(const DdsConfig& cfg) : config(cfg) {
  validate_config(config);
  if (config.profiles_file.empty()) config.profiles_file = default_profiles_file();
  const std::set<std::string> defined = ProfileRegistry::instance().load(config.profiles_file);
  // Fail now, not at the first writer, when the file lacks a profile we use.
  auto require = [&](const std::string& profile) {
    if (defined.count(profile) == 0) {
      throw std::runtime_error("dds.profiles_file: no profile '" + profile + "' in '" +
                               config.profiles_file + "'");
    }
  };
  require(config.participant_profile);
  for (const char* profile : dds::kEndpointProfiles) require(profile);

  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos pqos;
  if (factory->get_participant_qos_from_profile(config.participant_profile, pqos) !=
      ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("dds.participant_profile: no participant profile '" +
                             config.participant_profile + "' in '" + config.profiles_file + "'");
  }
  pqos.name(config.name);
  participant = factory->create_participant(static_cast<fdds::DomainId_t>(config.domain_id), pqos);
  if (participant == nullptr) {
    throw std::runtime_error("dds: could not create a participant on domain " +
                             std::to_string(config.domain_id));
  }
  try {
    fdds::PublisherQos pub_qos = fdds::PUBLISHER_QOS_DEFAULT;
    fdds::SubscriberQos sub_qos = fdds::SUBSCRIBER_QOS_DEFAULT;
    if (!config.partition.empty()) {
      pub_qos.partition().push_back(config.partition.c_str());
      sub_qos.partition().push_back(config.partition.c_str());
    }
    publisher = participant->create_publisher(pub_qos);
    subscriber = participant->create_subscriber(sub_qos);
    if (publisher == nullptr || subscriber == nullptr) {
      throw std::runtime_error("dds: could not create the publisher and subscriber");
    }
    // Each endpoint profile must also be of the right kind (data_writer / data_reader).
    for (const char* profile : dds::kEndpointProfiles) {
      fdds::DataWriterQos wq;
      fdds::DataReaderQos rq;
      if (publisher->get_datawriter_qos_from_profile(profile, wq) != ReturnCode_t::RETCODE_OK &&
          subscriber->get_datareader_qos_from_profile(profile, rq) != ReturnCode_t::RETCODE_OK) {
        throw std::runtime_error(std::string("dds.profiles_file: profile '") + profile +
                                 "' in '" + config.profiles_file +
                                 "' is neither a data_writer nor a data_reader profile");
      }
    }
  } catch (...) {
    destroy();
    throw;
  }
}

DdsParticipant::Impl::~Impl() { destroy(); }

void DdsParticipant::Impl::destroy() {
  if (participant == nullptr) return;
  participant->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant);
  participant = nullptr;
  publisher = nullptr;
  subscriber = nullptr;
  topics_.clear();
}

fdds::Topic& DdsParticipant::Impl::topic(const char* name, fdds::TypeSupport type) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = topics_.find(name);
  if (it != topics_.end()) return *it->second;
  const std::string type_name = type.get_type_name();
  if (type.register_type(participant) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("dds: could not register type '" + type_name + "'");
  }
  fdds::Topic* t = participant->create_topic(name, type_name, fdds::TOPIC_QOS_DEFAULT);
  if (t == nullptr) {
    throw std::runtime_error(std::string("dds: could not create topic '") + name + "'");
  }
  topics_.emplace(name, t);
  return *t;
}

fdds::DataWriterQos DdsParticipant::Impl::writer_qos(const char* profile) const {
  fdds::DataWriterQos qos;
  if (publisher->get_datawriter_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error(std::string("dds: no data_writer profile '") + profile + "' in '" +
                             config.profiles_file + "'");
  }
  return qos;
}

fdds::DataReaderQos DdsParticipant::Impl::reader_qos(const char* profile) const {
  fdds::DataReaderQos qos;
  if (subscriber->get_datareader_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error(std::string("dds: no data_reader profile '") + profile + "' in '" +
                             config.profiles_file + "'");
  }
  return qos;
}

DdsParticipant::DdsParticipant(const DdsConfig& config) : impl_(std::make_unique<Impl>(config)) {}

DdsParticipant::~DdsParticipant() = default;

const DdsConfig& DdsParticipant::config() const { return impl_->config; }

fdds::DomainParticipant& DdsParticipant::native() { return *impl_->participant; }

DdsParticipant::Impl& DdsParticipant::impl() { return *impl_; }

}  // namespace punctual
