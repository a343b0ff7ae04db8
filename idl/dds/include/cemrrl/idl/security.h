// DDS Security (OMG DDS-Security 1.1 with Cyclone's builtin PKI-DH, Access-Permissions and
// AES-GCM-GMAC plugins) for a CEMRRL run: the files `cemrrl security init` makes, their
// checks, and the participant QoS properties that switch security on for one identity.
//
// A security folder holds one run's trust anchors and identities (docs/architecture.md,
// Security):
//   identity_ca.pem / .key       signs the identity certificates (the "run CA")
//   permissions_ca.pem / .key    signs governance and permissions (S/MIME)
//   learner.pem / .key           learner processes (both roles)
//   actor.pem / .key             every actor process
//   monitor.pem / .key           the launcher's read-only view of the run
//   governance_sign.p7s          discovery, liveliness and data signed (GMAC)
//   governance_encrypt.p7s       the same, encrypted (AES-GCM)
//   permissions_<identity>.p7s   that identity's grant (who may publish what); one file
//                                per identity, see CreateSecurityDir
//   permissions.xml              every grant, for reading
// The .xml files next to the .p7s ones are their readable (unsigned) text.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "cemrrl/base/result.h"

namespace cemrrl::idl {

// The identities a security folder holds, in grant order.
inline constexpr const char* kSecurityIdentities[] = {"learner", "actor", "monitor"};

struct SecurityOptions {
  std::string dir;       // "" = DDS Security off
  std::string identity;  // one of kSecurityIdentities
  bool encrypt = false;  // governance_encrypt.p7s (AES-GCM) instead of governance_sign.p7s
  bool enabled() const { return !dir.empty(); }
};

struct SecurityInitOptions {
  std::string dir;
  int days = 3650;     // validity of the certificates and grants
  bool force = false;  // replace an existing folder's files (new CA: old certs stop working)
  // Also a "ddsperf" identity allowed only Cyclone ddsperf's DDSPerf* topics, to measure
  // the secured transport with the same CA and governance (docs/benchmarks.md).
  bool ddsperf = false;
};

// Makes a new run CA, permissions CA, the three identities (ECDSA P-256), both governance
// documents and the permissions, signed. Private keys are written 0600. FailedPrecondition
// if the folder already holds a CA and !force; kInternal naming the file on I/O errors.
Status CreateSecurityDir(const SecurityInitOptions& options);

// Checks what a participant with `options` will load, before Cyclone sees it, so a bad
// folder is one line naming the file: each file readable, the identity certificate issued
// by this folder's identity CA and currently valid, the private key its key, governance and
// permissions signed by the permissions CA. kNotFound / kInvalidArgument / kFailedPrecondition.
Status CheckSecurity(const SecurityOptions& options);

// The dds.sec.* participant QoS properties (library paths included) for `options`.
// Errors: CheckSecurity's, and kNotFound when a plugin library is missing.
Result<std::vector<std::pair<std::string, std::string>>> SecurityProperties(
    const SecurityOptions& options);

// Where the plugin libraries are looked for: $CEMRRL_DDS_SECURITY_LIBDIR if set, else the
// folder found when the project was configured (Debian: .../libddsc0debian).
std::string SecurityLibraryDir();

// True if a Cyclone XML configuration (inline or the file it names) has a <Security>
// section, i.e. it expects every participant to be secured.
bool DdsConfigWantsSecurity(const std::string& resolved_config);

}  // namespace cemrrl::idl
