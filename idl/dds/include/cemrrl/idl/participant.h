// A DDS domain participant bound to a Cyclone XML configuration (loopback by default).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>

#include "cemrrl/base/result.h"
#include "cemrrl/idl/entity.h"
#include "cemrrl/idl/security.h"

namespace cemrrl::idl {

struct ParticipantOptions {
  ParticipantOptions() = default;
  // Positional, as every call site writes it: {domain, config} or {domain, config, security}
  // (a constructor, so leaving `security` out is not a missing-initializer warning).
  ParticipantOptions(uint32_t domain, std::string cfg = "", SecurityOptions sec = {})
      : domain_id(domain), config(std::move(cfg)), security(std::move(sec)) {}

  uint32_t domain_id = 0;  // 0..230 (Cyclone port mapping)
  // Cyclone configuration: "" = the file named by $CEMRRL_DDS_CONFIG if set, else the
  // built-in deploy/cyclonedds/loopback.xml; otherwise a file path, a file:// URI or
  // inline XML starting with '<'. The first participant of a domain in a process fixes
  // the domain's configuration; later ones share it.
  std::string config;
  // DDS Security for this participant (security.h); off when security.dir is empty. A
  // configuration with a <Security> section refuses participants without it.
  SecurityOptions security;
};

// The configuration string Participant::Create would hand to Cyclone for `config`.
std::string ResolveDdsConfig(const std::string& config);

namespace detail {
struct DomainRef;  // process-wide refcount of an explicitly created Cyclone domain
}

// Move-only RAII participant. Thread-safe to share (const) between threads, as Cyclone is.
// Destroy readers and writers before their participant (doing otherwise is safe, too).
class Participant {
 public:
  // Errors: kInvalidArgument for a bad domain id or configuration; CheckSecurity's errors
  // (naming the file) for a bad security folder; kFailedPrecondition when Cyclone refuses
  // the secured participant; kInternal otherwise.
  static Result<Participant> Create(const ParticipantOptions& options = {});

  int32_t handle() const { return participant_.get(); }
  uint32_t domain_id() const { return domain_id_; }
  // The participant's DDS GUID as 32 hex digits (what Writer::MatchedReaderOf looks for).
  std::string Guid() const;

 private:
  Participant() = default;
  std::shared_ptr<detail::DomainRef> domain_;  // declared first: outlives participant_
  detail::Entity participant_;
  uint32_t domain_id_ = 0;
};

}  // namespace cemrrl::idl
