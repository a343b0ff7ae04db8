#include "cemrrl/idl/participant.h"

#include <dds/dds.h>
#include <spdlog/spdlog.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>

#include "loopback_xml.h"

namespace cemrrl::idl {
namespace {
std::mutex g_domains_mu;
}  // namespace

namespace detail {

// Deletes the explicitly created domain when its last participant in this process goes;
// under the registry lock so a concurrent Create never sees a half-deleted domain.
struct DomainRef {
  Entity domain;
  std::string config;
  ~DomainRef() {
    std::lock_guard<std::mutex> lock(g_domains_mu);
    domain.Reset();
  }
};

}  // namespace detail

namespace {

std::map<uint32_t, std::weak_ptr<detail::DomainRef>>& Domains() {
  static std::map<uint32_t, std::weak_ptr<detail::DomainRef>> domains;
  return domains;
}

// One domain per id and process, created with our configuration before any participant.
Result<std::shared_ptr<detail::DomainRef>> AcquireDomain(uint32_t domain_id,
                                                         const std::string& config) {
  std::lock_guard<std::mutex> lock(g_domains_mu);
  std::weak_ptr<detail::DomainRef>& slot = Domains()[domain_id];
  if (std::shared_ptr<detail::DomainRef> existing = slot.lock()) {
    if (existing->config != config) {
      spdlog::warn("DDS domain {} already configured in this process; ignoring config {}",
                   domain_id, config.substr(0, 80));
    }
    return existing;
  }
  const dds_entity_t domain = dds_create_domain(domain_id, config.c_str());
  // The ref is made only once the domain exists: a ref dropped here, under the lock its
  // destructor takes, would deadlock this thread (a configuration Cyclone refuses did).
  if (domain < 0 && domain != DDS_RETCODE_PRECONDITION_NOT_MET) {
    return detail::FromDds(domain, "dds_create_domain(" + std::to_string(domain_id) +
                                       ") refused the DDS configuration " +
                                       config.substr(0, 80) +
                                       " (Cyclone's line before this one says why)");
  }
  auto ref = std::make_shared<detail::DomainRef>();
  ref->config = config;
  if (domain == DDS_RETCODE_PRECONDITION_NOT_MET) {
    // Created implicitly by code outside this wrapper: share it as configured there.
    spdlog::warn("DDS domain {} existed before cemrrl configured it", domain_id);
  } else {
    ref->domain = detail::Entity(domain);
  }
  slot = ref;
  return ref;
}

}  // namespace

std::string ResolveDdsConfig(const std::string& config) {
  std::string chosen = config;
  if (chosen.empty()) {
    const char* env = std::getenv("CEMRRL_DDS_CONFIG");
    if (env == nullptr || *env == '\0') return detail::kLoopbackXml;
    chosen = env;
  }
  if (chosen.front() == '<' || chosen.rfind("file://", 0) == 0) return chosen;
  return "file://" + chosen;
}

std::string Participant::Guid() const {
  dds_guid_t guid{};
  if (dds_get_guid(participant_.get(), &guid) != DDS_RETCODE_OK) return {};
  return detail::GuidHex(guid.v);
}

Result<Participant> Participant::Create(const ParticipantOptions& options) {
  if (options.domain_id > 230) {
    return InvalidArgument("ParticipantOptions.domain_id " + std::to_string(options.domain_id) +
                           ": must be <= 230");
  }
  const std::string config = ResolveDdsConfig(options.config);
  if (config.rfind("file://", 0) == 0 && !std::filesystem::exists(config.substr(7))) {
    return NotFound("DDS configuration file " + config.substr(7) + " does not exist");
  }
  CEMRRL_ASSIGN_OR_RETURN(std::shared_ptr<detail::DomainRef> domain,
                          AcquireDomain(options.domain_id, config));
  const std::string where = "dds_create_participant(domain " +
                            std::to_string(options.domain_id) + ")";
  std::unique_ptr<dds_qos_t, void (*)(dds_qos_t*)> qos(dds_create_qos(), dds_delete_qos);
  if (options.security.enabled()) {
    CEMRRL_ASSIGN_OR_RETURN(auto props, SecurityProperties(options.security));
    for (const auto& [name, value] : props) dds_qset_prop(qos.get(), name.c_str(), value.c_str());
  } else if (DdsConfigWantsSecurity(config)) {
    // Such a configuration names no identity of ours; failing here beats Cyclone's bare
    // "not allowed by security" on a folder nobody gave.
    return FailedPrecondition("DDS configuration " + config.substr(0, 80) +
                              " enables DDS Security: give --security DIR "
                              "(made by `cemrrl security init --dir DIR`)");
  }
  const dds_entity_t participant = dds_create_participant(options.domain_id, qos.get(), nullptr);
  if (participant == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) {
    return FailedPrecondition(where + ": Cyclone refused the DDS Security setup of identity '" +
                              options.security.identity + "' in '" + options.security.dir +
                              "' (plugins in " + SecurityLibraryDir() + ")");
  }
  CEMRRL_RETURN_IF_ERROR(detail::FromDds(participant, where));
  if (options.security.enabled()) {
    spdlog::debug("DDS participant secured as '{}' ({}, {})", options.security.identity,
                  options.security.dir, options.security.encrypt ? "encrypted" : "signed");
  }
  Participant result;
  result.domain_ = std::move(domain);
  result.participant_ = detail::Entity(participant);
  result.domain_id_ = options.domain_id;
  return result;
}

}  // namespace cemrrl::idl
