#include "cemrrl/idl/security.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>
#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/rand.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

namespace cemrrl::idl {
namespace {

namespace fs = std::filesystem;

template <typename T, void (*F)(T*)>
struct Free {
  void operator()(T* p) const { F(p); }
};
using KeyPtr = std::unique_ptr<EVP_PKEY, Free<EVP_PKEY, EVP_PKEY_free>>;
using CertPtr = std::unique_ptr<X509, Free<X509, X509_free>>;
using BioPtr = std::unique_ptr<BIO, Free<BIO, BIO_free_all>>;
using P7Ptr = std::unique_ptr<PKCS7, Free<PKCS7, PKCS7_free>>;
using StorePtr = std::unique_ptr<X509_STORE, Free<X509_STORE, X509_STORE_free>>;

// The topics of idl/dds/include/cemrrl/idl/topic.h (a test checks the two stay equal).
constexpr const char* kTransition = "cemrrl/transition";
constexpr const char* kTrajectory = "cemrrl/trajectory";
constexpr const char* kWeights = "cemrrl/policy_weights";
constexpr const char* kStats = "cemrrl/episode_stats";
constexpr const char* kStatus = "cemrrl/status";

struct Grant {
  const char* identity;
  std::vector<const char*> publish, subscribe;
};

// Least privilege: only the learner writes what actors act on (weights) and what the
// actor-critic learns from (trajectories); actors write only experience and their status;
// the launcher's monitor only reads.
const std::vector<Grant>& Grants() {
  static const std::vector<Grant> grants = {
      {"learner", {kTrajectory, kWeights, kStatus}, {kTransition, kTrajectory, kStatus}},
      {"actor", {kTransition, kStats, kStatus}, {kWeights, kStatus}},
      {"monitor", {}, {kStats, kStatus, kWeights}},
  };
  return grants;
}

// Opt-in (init --ddsperf): Cyclone's ddsperf measuring the secured transport; its topics
// only, so the key cannot touch a cemrrl topic.
const Grant& DdsperfGrant() {
  static const Grant grant = {"ddsperf", {"DDSPerf*"}, {"DDSPerf*"}};
  return grant;
}

std::string SslError() {
  const unsigned long e = ERR_get_error();
  if (e == 0) return "unknown OpenSSL error";
  char buf[256];
  ERR_error_string_n(e, buf, sizeof(buf));
  ERR_clear_error();
  return buf;
}

std::string Path(const std::string& dir, const std::string& name) {
  return (fs::path(dir) / name).string();
}

Result<std::string> ReadFile(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::error_code ec;
    if (!fs::exists(path, ec)) return NotFound(std::string(what) + " '" + path + "': no such file");
    return FailedPrecondition(std::string(what) + " '" + path + "': cannot be read");
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Keys 0600 from the start (never briefly world-readable), the rest 0644.
Status WriteFile(const std::string& path, const std::string& text, bool secret) {
  const mode_t mode = secret ? 0600 : 0644;
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, mode);
  if (fd < 0) return Internal("cannot write '" + path + "': " + std::strerror(errno));
  bool ok = ::fchmod(fd, mode) == 0;
  size_t done = 0;
  while (ok && done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    ok = n > 0;
    if (ok) done += static_cast<size_t>(n);
  }
  ok = (::close(fd) == 0) && ok;
  if (!ok) return Internal("cannot write '" + path + "': " + std::strerror(errno));
  return OkStatus();
}

std::string BioText(BIO* bio) {
  char* data = nullptr;
  const long n = BIO_get_mem_data(bio, &data);
  return std::string(data, static_cast<size_t>(n));
}

Result<KeyPtr> NewKey() {
  KeyPtr key(EVP_EC_gen("P-256"));
  if (!key) return Internal("P-256 key generation: " + SslError());
  return key;
}

bool AddExt(X509* cert, X509* issuer, int nid, const char* value) {
  X509V3_CTX ctx;
  X509V3_set_ctx(&ctx, issuer, cert, nullptr, nullptr, 0);
  X509_EXTENSION* ext = X509V3_EXT_conf_nid(nullptr, &ctx, nid, value);
  if (ext == nullptr) return false;
  const bool ok = X509_add_ext(cert, ext, -1) == 1;
  X509_EXTENSION_free(ext);
  return ok;
}

// issuer == nullptr: self-signed CA.
Result<CertPtr> NewCert(EVP_PKEY* key, const std::string& cn, const std::string& org, int days,
                        X509* issuer, EVP_PKEY* issuer_key) {
  CertPtr cert(X509_new());
  bool ok = cert && X509_set_version(cert.get(), 2) == 1;
  unsigned char serial[16];
  ok = ok && RAND_bytes(serial, sizeof(serial)) == 1;
  serial[0] &= 0x7f;  // positive
  BIGNUM* bn = ok ? BN_bin2bn(serial, sizeof(serial), nullptr) : nullptr;
  ok = ok && bn && BN_to_ASN1_INTEGER(bn, X509_get_serialNumber(cert.get())) != nullptr;
  BN_free(bn);
  // An hour back: hosts whose clocks differ a little still accept a fresh certificate.
  ok = ok && X509_gmtime_adj(X509_getm_notBefore(cert.get()), -3600) != nullptr;
  ok = ok && X509_time_adj_ex(X509_getm_notAfter(cert.get()), days, 0, nullptr) != nullptr;
  ok = ok && X509_set_pubkey(cert.get(), key) == 1;
  X509_NAME* name = ok ? X509_get_subject_name(cert.get()) : nullptr;
  ok = ok && X509_NAME_add_entry_by_txt(name, "O", MBSTRING_ASC,
                                        reinterpret_cast<const unsigned char*>(org.c_str()), -1,
                                        -1, 0) == 1;
  ok = ok && X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_ASC,
                                        reinterpret_cast<const unsigned char*>(cn.c_str()), -1,
                                        -1, 0) == 1;
  X509* signer = issuer ? issuer : cert.get();
  ok = ok && X509_set_issuer_name(cert.get(), X509_get_subject_name(signer)) == 1;
  if (issuer == nullptr) {
    ok = ok && AddExt(cert.get(), signer, NID_basic_constraints, "critical,CA:TRUE");
    ok = ok && AddExt(cert.get(), signer, NID_key_usage, "critical,digitalSignature,keyCertSign,cRLSign");
  } else {
    ok = ok && AddExt(cert.get(), signer, NID_basic_constraints, "critical,CA:FALSE");
    ok = ok && AddExt(cert.get(), signer, NID_key_usage, "critical,digitalSignature,keyAgreement");
  }
  ok = ok && AddExt(cert.get(), signer, NID_subject_key_identifier, "hash");
  ok = ok && X509_sign(cert.get(), issuer_key ? issuer_key : key, EVP_sha256()) > 0;
  if (!ok) return Internal("certificate '" + cn + "': " + SslError());
  return cert;
}

Status WriteCertAndKey(const std::string& dir, const std::string& stem, X509* cert,
                       EVP_PKEY* key) {
  BioPtr cb(BIO_new(BIO_s_mem())), kb(BIO_new(BIO_s_mem()));
  if (!PEM_write_bio_X509(cb.get(), cert) ||
      !PEM_write_bio_PrivateKey(kb.get(), key, nullptr, nullptr, 0, nullptr, nullptr)) {
    return Internal(stem + ": PEM encoding: " + SslError());
  }
  CEMRRL_RETURN_IF_ERROR(WriteFile(Path(dir, stem + ".pem"), BioText(cb.get()), false));
  return WriteFile(Path(dir, stem + ".key"), BioText(kb.get()), true);
}

// S/MIME, detached, text: what the DDS Security spec asks for
// (= openssl smime -sign -text -in doc.xml -signer ca.pem -inkey ca.key).
Result<std::string> SmimeSign(const std::string& doc, X509* cert, EVP_PKEY* key) {
  const int flags = PKCS7_DETACHED | PKCS7_STREAM | PKCS7_TEXT;
  BioPtr in(BIO_new_mem_buf(doc.data(), static_cast<int>(doc.size())));
  P7Ptr p7(PKCS7_sign(cert, key, nullptr, in.get(), flags));
  if (!p7) return Internal("S/MIME signing: " + SslError());
  BioPtr out(BIO_new(BIO_s_mem()));
  if (!SMIME_write_PKCS7(out.get(), p7.get(), in.get(), flags)) {
    return Internal("S/MIME writing: " + SslError());
  }
  return BioText(out.get());
}

std::string XmlDate(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

constexpr const char* kDomains =
    "<domains><id_range><min>0</min><max>230</max></id_range></domains>";

std::string GovernanceXml(bool encrypt) {
  const char* kind = encrypt ? "ENCRYPT" : "SIGN";
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<!-- CEMRRL governance (cemrrl security init): only authenticated participants join; "
       "discovery, liveliness and every topic's data are "
    << (encrypt ? "encrypted" : "signed") << "; reads and writes need a grant. -->\n"
    << "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
       "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/"
       "omg_shared_ca_governance.xsd\">\n"
    << "  <domain_access_rules>\n    <domain_rule>\n      " << kDomains << "\n"
    << "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
    << "      <enable_join_access_control>true</enable_join_access_control>\n"
    << "      <discovery_protection_kind>" << kind << "</discovery_protection_kind>\n"
    << "      <liveliness_protection_kind>" << kind << "</liveliness_protection_kind>\n"
    << "      <rtps_protection_kind>NONE</rtps_protection_kind>\n"
    << "      <topic_access_rules>\n        <topic_rule>\n"
    << "          <topic_expression>*</topic_expression>\n"
    << "          <enable_discovery_protection>true</enable_discovery_protection>\n"
    << "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
    << "          <enable_read_access_control>true</enable_read_access_control>\n"
    << "          <enable_write_access_control>true</enable_write_access_control>\n"
    << "          <metadata_protection_kind>" << kind << "</metadata_protection_kind>\n"
    << "          <data_protection_kind>" << kind << "</data_protection_kind>\n"
    << "        </topic_rule>\n      </topic_access_rules>\n"
    << "    </domain_rule>\n  </domain_access_rules>\n</dds>\n";
  return x.str();
}

std::string Subject(const std::string& identity, const std::string& org) {
  return "CN=cemrrl-" + identity + ",O=" + org;
}

// identity "" = every grant (the readable overview); else only that identity's grant.
std::string PermissionsXml(const std::string& org, int days, const std::string& only,
                           bool ddsperf) {
  const std::time_t now = std::time(nullptr);
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<!-- CEMRRL permissions (cemrrl security init): what each identity may publish and "
       "subscribe to; everything else is denied. -->\n"
    << "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
       "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/"
       "omg_shared_ca_permissions.xsd\">\n  <permissions>\n";
  auto topics = [&](const char* what, const std::vector<const char*>& list) {
    if (list.empty()) return;
    x << "        <" << what << ">\n          <topics>\n";
    for (const char* t : list) x << "            <topic>" << t << "</topic>\n";
    // Any partition: the run id is the partition and is chosen at launch time; the CA is
    // per run, so a grant never reaches another run's processes.
    x << "          </topics>\n          <partitions><partition>*</partition></partitions>\n"
      << "        </" << what << ">\n";
  };
  std::vector<Grant> grants = Grants();
  if (ddsperf) grants.push_back(DdsperfGrant());
  for (const Grant& g : grants) {
    if (!only.empty() && only != g.identity) continue;
    x << "    <grant name=\"cemrrl_" << g.identity << "\">\n"
      << "      <subject_name>" << Subject(g.identity, org) << "</subject_name>\n"
      << "      <validity><not_before>" << XmlDate(now - 3600) << "</not_before><not_after>"
      << XmlDate(now + static_cast<std::time_t>(days) * 86400) << "</not_after></validity>\n"
      << "      <allow_rule>\n        " << kDomains << "\n";
    topics("publish", g.publish);
    topics("subscribe", g.subscribe);
    x << "      </allow_rule>\n      <default>DENY</default>\n    </grant>\n";
  }
  x << "  </permissions>\n</dds>\n";
  return x.str();
}

Result<CertPtr> LoadCert(const std::string& path, const char* what) {
  CEMRRL_ASSIGN_OR_RETURN(std::string pem, ReadFile(path, what));
  BioPtr bio(BIO_new_mem_buf(pem.data(), static_cast<int>(pem.size())));
  CertPtr cert(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  if (!cert) {
    ERR_clear_error();
    return InvalidArgument(std::string(what) + " '" + path + "': not a PEM certificate");
  }
  return cert;
}

Status CheckValidity(X509* cert, const std::string& path, const char* what) {
  if (X509_cmp_current_time(X509_get0_notBefore(cert)) >= 0) {
    return FailedPrecondition(std::string(what) + " '" + path + "': not valid yet");
  }
  if (X509_cmp_current_time(X509_get0_notAfter(cert)) <= 0) {
    return FailedPrecondition(std::string(what) + " '" + path + "': expired");
  }
  return OkStatus();
}

Status CheckSigned(const std::string& path, const char* what, X509* ca, const std::string& ca_path) {
  CEMRRL_ASSIGN_OR_RETURN(std::string smime, ReadFile(path, what));
  BioPtr in(BIO_new_mem_buf(smime.data(), static_cast<int>(smime.size())));
  BIO* content = nullptr;
  P7Ptr p7(SMIME_read_PKCS7(in.get(), &content));
  BioPtr content_owner(content);
  if (!p7) {
    ERR_clear_error();
    return InvalidArgument(std::string(what) + " '" + path + "': not an S/MIME signed document");
  }
  StorePtr store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), ca);
  BioPtr out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content, out.get(), PKCS7_TEXT) != 1) {
    ERR_clear_error();
    return FailedPrecondition(std::string(what) + " '" + path + "': not signed by the "
                              "permissions CA '" + ca_path + "'");
  }
  return OkStatus();
}

bool KnownIdentity(const std::string& id) {
  for (const char* k : kSecurityIdentities) {
    if (id == k) return true;
  }
  return id == DdsperfGrant().identity;
}

std::string GovernanceFile(const SecurityOptions& o) {
  return Path(o.dir, o.encrypt ? "governance_encrypt.p7s" : "governance_sign.p7s");
}

}  // namespace

Status CreateSecurityDir(const SecurityInitOptions& o) {
  if (o.dir.empty()) return InvalidArgument("security init: no folder given");
  if (o.days < 1) return InvalidArgument("security init: --days " + std::to_string(o.days) +
                                         ": must be >= 1");
  std::error_code ec;
  if (!o.force && fs::exists(Path(o.dir, "identity_ca.pem"), ec)) {
    return FailedPrecondition("security folder '" + o.dir + "' already has a CA "
                              "(identity_ca.pem); --force replaces it");
  }
  fs::create_directories(o.dir, ec);
  if (ec) return Internal("cannot create '" + o.dir + "': " + ec.message());
  // The CA keys are as sensitive as the identities: the folder is for the run's owner.
  ::chmod(o.dir.c_str(), 0700);
  // A random tag names this folder's CAs and subjects, so two folders never trust each
  // other's identities even by name.
  unsigned char tag_bytes[6];
  if (RAND_bytes(tag_bytes, sizeof(tag_bytes)) != 1) return Internal("RAND_bytes: " + SslError());
  std::string org = "cemrrl-run-";
  for (unsigned char b : tag_bytes) org += fmt::format("{:02x}", b);

  CEMRRL_ASSIGN_OR_RETURN(KeyPtr id_ca_key, NewKey());
  CEMRRL_ASSIGN_OR_RETURN(CertPtr id_ca,
                          NewCert(id_ca_key.get(), "cemrrl-identity-ca", org, o.days, nullptr, nullptr));
  CEMRRL_RETURN_IF_ERROR(WriteCertAndKey(o.dir, "identity_ca", id_ca.get(), id_ca_key.get()));
  CEMRRL_ASSIGN_OR_RETURN(KeyPtr perm_ca_key, NewKey());
  CEMRRL_ASSIGN_OR_RETURN(CertPtr perm_ca, NewCert(perm_ca_key.get(), "cemrrl-permissions-ca",
                                                   org, o.days, nullptr, nullptr));
  CEMRRL_RETURN_IF_ERROR(
      WriteCertAndKey(o.dir, "permissions_ca", perm_ca.get(), perm_ca_key.get()));
  std::vector<std::string> identities(std::begin(kSecurityIdentities), std::end(kSecurityIdentities));
  if (o.ddsperf) identities.push_back(DdsperfGrant().identity);
  for (const std::string& identity : identities) {
    CEMRRL_ASSIGN_OR_RETURN(KeyPtr key, NewKey());
    CEMRRL_ASSIGN_OR_RETURN(CertPtr cert, NewCert(key.get(), "cemrrl-" + identity,
                                                  org, o.days, id_ca.get(), id_ca_key.get()));
    CEMRRL_RETURN_IF_ERROR(WriteCertAndKey(o.dir, identity, cert.get(), key.get()));
  }
  struct Doc {
    std::string stem, xml;
  };
  // One permissions document per identity: a participant then shows peers only its own
  // grant. (Cyclone 0.10.2's access control holds one set of local rights per domain and
  // process, the first participant's: measured, a learner and an actor participant in one
  // process both got the first's rights; so every process has a single identity.)
  std::vector<Doc> docs = {{"governance_sign", GovernanceXml(false)},
                           {"governance_encrypt", GovernanceXml(true)},
                           {"permissions", PermissionsXml(org, o.days, "", o.ddsperf)}};
  for (const std::string& identity : identities) {
    docs.push_back({"permissions_" + identity, PermissionsXml(org, o.days, identity, o.ddsperf)});
  }
  for (const Doc& d : docs) {
    CEMRRL_ASSIGN_OR_RETURN(std::string signed_doc, SmimeSign(d.xml, perm_ca.get(), perm_ca_key.get()));
    CEMRRL_RETURN_IF_ERROR(WriteFile(Path(o.dir, d.stem + ".xml"), d.xml, false));
    CEMRRL_RETURN_IF_ERROR(WriteFile(Path(o.dir, d.stem + ".p7s"), signed_doc, false));
  }
  return OkStatus();
}

Status CheckSecurity(const SecurityOptions& o) {
  if (!o.enabled()) return OkStatus();
  if (!KnownIdentity(o.identity)) {
    return InvalidArgument("DDS Security identity '" + o.identity +
                           "': expected learner, actor or monitor");
  }
  std::error_code ec;
  if (!fs::is_directory(o.dir, ec)) {
    return NotFound("security folder '" + o.dir + "': no such folder (make one with `cemrrl "
                    "security init --dir " + o.dir + "`)");
  }
  const std::string ca_path = Path(o.dir, "identity_ca.pem");
  const std::string cert_path = Path(o.dir, o.identity + ".pem");
  const std::string key_path = Path(o.dir, o.identity + ".key");
  const std::string perm_ca_path = Path(o.dir, "permissions_ca.pem");
  CEMRRL_ASSIGN_OR_RETURN(CertPtr ca, LoadCert(ca_path, "identity CA"));
  CEMRRL_ASSIGN_OR_RETURN(CertPtr cert, LoadCert(cert_path, "identity certificate"));
  CEMRRL_RETURN_IF_ERROR(CheckValidity(ca.get(), ca_path, "identity CA"));
  CEMRRL_RETURN_IF_ERROR(CheckValidity(cert.get(), cert_path, "identity certificate"));
  EVP_PKEY* ca_pub = X509_get0_pubkey(ca.get());
  if (ca_pub == nullptr || X509_verify(cert.get(), ca_pub) != 1) {
    ERR_clear_error();
    return FailedPrecondition("identity certificate '" + cert_path + "': not issued by the "
                              "identity CA '" + ca_path + "'");
  }
  CEMRRL_ASSIGN_OR_RETURN(std::string key_pem, ReadFile(key_path, "private key"));
  BioPtr kb(BIO_new_mem_buf(key_pem.data(), static_cast<int>(key_pem.size())));
  KeyPtr key(PEM_read_bio_PrivateKey(kb.get(), nullptr, nullptr, nullptr));
  if (!key) {
    ERR_clear_error();
    return InvalidArgument("private key '" + key_path + "': not an unencrypted PEM private key");
  }
  if (X509_check_private_key(cert.get(), key.get()) != 1) {
    ERR_clear_error();
    return FailedPrecondition("private key '" + key_path + "': does not belong to '" +
                              cert_path + "'");
  }
  CEMRRL_ASSIGN_OR_RETURN(CertPtr perm_ca, LoadCert(perm_ca_path, "permissions CA"));
  CEMRRL_RETURN_IF_ERROR(CheckValidity(perm_ca.get(), perm_ca_path, "permissions CA"));
  CEMRRL_RETURN_IF_ERROR(CheckSigned(GovernanceFile(o), "governance", perm_ca.get(), perm_ca_path));
  CEMRRL_RETURN_IF_ERROR(CheckSigned(Path(o.dir, "permissions_" + o.identity + ".p7s"),
                                     "permissions", perm_ca.get(), perm_ca_path));
  return OkStatus();
}

std::string SecurityLibraryDir() {
  const char* env = std::getenv("CEMRRL_DDS_SECURITY_LIBDIR");
  if (env != nullptr && *env != '\0') return env;
  return CEMRRL_DDS_SECURITY_LIBDIR;
}

Result<std::vector<std::pair<std::string, std::string>>> SecurityProperties(
    const SecurityOptions& o) {
  CEMRRL_RETURN_IF_ERROR(CheckSecurity(o));
  const std::string libdir = SecurityLibraryDir();
  struct Plugin {
    const char* prefix;
    const char* lib;
    const char* name;
  };
  const Plugin plugins[] = {{"dds.sec.auth", "libdds_security_auth.so", "authentication"},
                            {"dds.sec.access", "libdds_security_ac.so", "access_control"},
                            {"dds.sec.crypto", "libdds_security_crypto.so", "crypto"}};
  std::vector<std::pair<std::string, std::string>> props;
  for (const Plugin& p : plugins) {
    const std::string lib = Path(libdir, p.lib);
    std::error_code ec;
    if (!fs::exists(lib, ec)) {
      return NotFound("DDS Security plugin '" + lib + "': no such file (install cyclonedds-dev "
                      "or set CEMRRL_DDS_SECURITY_LIBDIR)");
    }
    const std::string prefix = p.prefix;
    props.emplace_back(prefix + ".library.path", lib);
    props.emplace_back(prefix + ".library.init", std::string("init_") + p.name);
    props.emplace_back(prefix + ".library.finalize", std::string("finalize_") + p.name);
  }
  auto uri = [&](const std::string& name) { return "file:" + fs::absolute(Path(o.dir, name)).string(); };
  props.emplace_back("dds.sec.auth.identity_ca", uri("identity_ca.pem"));
  props.emplace_back("dds.sec.auth.identity_certificate", uri(o.identity + ".pem"));
  props.emplace_back("dds.sec.auth.private_key", uri(o.identity + ".key"));
  props.emplace_back("dds.sec.access.permissions_ca", uri("permissions_ca.pem"));
  props.emplace_back("dds.sec.access.governance",
                     uri(o.encrypt ? "governance_encrypt.p7s" : "governance_sign.p7s"));
  props.emplace_back("dds.sec.access.permissions", uri("permissions_" + o.identity + ".p7s"));
  return props;
}

bool DdsConfigWantsSecurity(const std::string& resolved) {
  std::string text = resolved;
  if (resolved.rfind("file://", 0) == 0) {
    std::ifstream in(resolved.substr(7));
    std::ostringstream ss;
    ss << in.rdbuf();
    text = ss.str();
  }
  // Comments may mention the element; only a real start tag counts.
  std::string stripped;
  for (size_t i = 0; i < text.size();) {
    if (text.compare(i, 4, "<!--") == 0) {
      const size_t end = text.find("-->", i + 4);
      if (end == std::string::npos) break;
      i = end + 3;
    } else {
      stripped += text[i++];
    }
  }
  return stripped.find("<Security>") != std::string::npos ||
         stripped.find("<Security ") != std::string::npos;
}

}  // namespace cemrrl::idl
