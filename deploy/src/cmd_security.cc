// `cemrrl security init --dir DIR [--days N] [--force]`: a run's DDS Security folder (a
// new run CA, permissions CA, learner / actor / monitor identities, signed governance and
// permissions; idl/security.h). Every process of a secured run is then given
// `--security DIR` (or distributed.security.dir); copy DIR to each host of a multi-host run.
// `cemrrl security check --dir DIR [--identity NAME] [--encrypt]` checks a folder as a
// participant would load it.
#include <spdlog/spdlog.h>

#include <memory>
#include <string>

#include "cemrrl/idl/security.h"
#include "cemrrl/run/util.h"
#include "command.h"

namespace cemrrl::deploy {

using run::ReportError;
namespace {

struct SecurityFlags {
  idl::SecurityInitOptions init;
  std::string identity;
  bool encrypt = false;
};

int RunInit(const SecurityFlags& f) {
  const Status st = idl::CreateSecurityDir(f.init);
  if (!st.ok()) return ReportError("security init", st);
  spdlog::info("security folder {}: run CA, permissions CA, identities learner, actor, "
               "monitor (ECDSA P-256, {} days), governance_sign.p7s, governance_encrypt.p7s, "
               "permissions.p7s",
               f.init.dir, f.init.days);
  return 0;
}

int RunCheck(const SecurityFlags& f) {
  std::vector<std::string> ids;
  if (f.identity.empty()) {
    for (const char* id : idl::kSecurityIdentities) ids.emplace_back(id);
  } else {
    ids.push_back(f.identity);
  }
  for (const std::string& id : ids) {
    const Status st = idl::SecurityProperties({f.init.dir, id, f.encrypt}).status();
    if (!st.ok()) return ReportError("security check", st);
  }
  spdlog::info("security folder {}: ok ({} governance, plugins in {})", f.init.dir,
               f.encrypt ? "encrypt" : "sign", idl::SecurityLibraryDir());
  return 0;
}

std::function<int()> SetUp(CLI::App* sub) {
  auto f = std::make_shared<SecurityFlags>();
  sub->require_subcommand(1);
  CLI::App* init = sub->add_subcommand("init", "Make a run's CAs, identities, governance and "
                                               "permissions");
  init->add_option("--dir", f->init.dir, "Folder to create (private keys 0600)")->required();
  init->add_option("--days", f->init.days, "Validity of certificates and grants")
      ->capture_default_str();
  init->add_flag("--force", f->init.force, "Replace the CA of an existing folder");
  init->add_flag("--ddsperf", f->init.ddsperf,
                 "Also a 'ddsperf' identity (DDSPerf* topics only) for Cyclone's ddsperf");
  CLI::App* check = sub->add_subcommand("check", "Check a security folder as a participant "
                                                 "loads it");
  check->add_option("--dir", f->init.dir, "Security folder")->required();
  check->add_option("--identity", f->identity, "learner, actor or monitor (default: all)");
  check->add_flag("--encrypt", f->encrypt, "Check governance_encrypt.p7s instead of _sign");
  return [f, init] { return init->parsed() ? RunInit(*f) : RunCheck(*f); };
}

const CommandRegistrar kReg{"security", "DDS Security: make (init) or check a run's "
                                        "certificates and permissions", &SetUp,
                            "cemrrl security init --dir sec"};

}  // namespace
}  // namespace cemrrl::deploy
