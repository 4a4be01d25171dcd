// `ocp security init` and the check of its files: a certificate authority, identities,
// governance and permissions for Fast DDS's built-in security plugins, made and verified with
// OpenSSL's libcrypto. The documents follow the OMG DDS Security 1.1 schemas in the element
// order Fast DDS's parsers require.
#include <ocp/dds.hpp>
#include <ocp/deployment.hpp>
#include <ocp/security.hpp>

#include <openssl/bio.h>
#include <openssl/bn.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/rand.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>

namespace ocp {

namespace fs = std::filesystem;

namespace {

constexpr const char* kHealth = "/ocp/health";
constexpr const char* kTick = "/ocp/clock/tick";
constexpr const char* kAck = "/ocp/clock/ack";
constexpr const char* kGrantsFile = "grants.txt";

// ---- libcrypto, with ownership ---------------------------------------------------------------

struct FreeKey { void operator()(EVP_PKEY* p) const { EVP_PKEY_free(p); } };
struct FreeX509 { void operator()(X509* p) const { X509_free(p); } };
struct FreeBio { void operator()(BIO* p) const { BIO_free_all(p); } };
struct FreePkcs7 { void operator()(PKCS7* p) const { PKCS7_free(p); } };
struct FreeStore { void operator()(X509_STORE* p) const { X509_STORE_free(p); } };
struct FreeStoreCtx { void operator()(X509_STORE_CTX* p) const { X509_STORE_CTX_free(p); } };
using Key = std::unique_ptr<EVP_PKEY, FreeKey>;
using Cert = std::unique_ptr<X509, FreeX509>;
using Bio = std::unique_ptr<BIO, FreeBio>;
using Pkcs7 = std::unique_ptr<PKCS7, FreePkcs7>;
using Store = std::unique_ptr<X509_STORE, FreeStore>;
using StoreCtx = std::unique_ptr<X509_STORE_CTX, FreeStoreCtx>;

std::string ssl_error() {
  std::string s;
  while (const unsigned long e = ERR_get_error()) {
    char buf[256];
    ERR_error_string_n(e, buf, sizeof buf);
    s += (s.empty() ? "" : "; ") + std::string(buf);
  }
  return s.empty() ? "no OpenSSL error reported" : s;
}

[[noreturn]] void fail(const std::string& what) { throw std::runtime_error(what + ": " + ssl_error()); }

std::string bio_text(BIO* b) {
  BUF_MEM* m = nullptr;
  BIO_get_mem_ptr(b, &m);
  return m ? std::string(m->data, m->length) : std::string();
}

/// ECDSA on P-256 signs with ecdsa-with-SHA256, which Fast DDS 2.9's plugins require of the CA.
Key make_key() {
  Key k(EVP_EC_gen("P-256"));
  if (!k) fail("cannot make a P-256 key");
  return k;
}

void add_ext(X509* x, X509V3_CTX* ctx, int nid, const char* value) {
  X509_EXTENSION* ex = X509V3_EXT_conf_nid(nullptr, ctx, nid, value);
  if (ex == nullptr) fail(std::string("cannot make the extension ") + value);
  X509_add_ext(x, ex, -1);
  X509_EXTENSION_free(ex);
}

/// A v3 certificate for `key` named CN=`cn`, signed by (issuer, issuer_key) or self-signed.
Cert make_cert(EVP_PKEY* key, const std::string& cn, X509* issuer, EVP_PKEY* issuer_key, bool ca,
               int days) {
  Cert x(X509_new());
  if (!x) fail("cannot allocate a certificate");
  X509_set_version(x.get(), 2);
  unsigned char serial[16];
  if (RAND_bytes(serial, sizeof serial) != 1) fail("no random serial number");
  serial[0] &= 0x7f;  // a positive integer
  BIGNUM* bn = BN_bin2bn(serial, sizeof serial, nullptr);
  BN_to_ASN1_INTEGER(bn, X509_get_serialNumber(x.get()));
  BN_free(bn);
  // An hour back: a peer whose clock is slightly behind still accepts it.
  X509_gmtime_adj(X509_getm_notBefore(x.get()), -3600);
  X509_gmtime_adj(X509_getm_notAfter(x.get()), static_cast<long>(days) * 86400L);
  X509_set_pubkey(x.get(), key);
  X509_NAME* name = X509_get_subject_name(x.get());
  X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_UTF8,
                             reinterpret_cast<const unsigned char*>(cn.c_str()), -1, -1, 0);
  X509_set_issuer_name(x.get(), issuer ? X509_get_subject_name(issuer) : name);
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, issuer ? issuer : x.get(), x.get(), nullptr, nullptr, 0);
  add_ext(x.get(), &ctx, NID_basic_constraints, ca ? "critical,CA:TRUE" : "critical,CA:FALSE");
  // The CA signs the governance and permissions documents too (S/MIME): digitalSignature.
  add_ext(x.get(), &ctx, NID_key_usage,
          ca ? "critical,keyCertSign,cRLSign,digitalSignature" : "critical,digitalSignature");
  if (X509_sign(x.get(), issuer_key ? issuer_key : key, EVP_sha256()) == 0) fail("cannot sign " + cn);
  return x;
}

/// Writes `text` to `p`; a secret (a private key) is readable by its owner only from the start.
void write_file(const fs::path& p, const std::string& text, bool secret = false) {
  fs::create_directories(p.parent_path());
  const int fd = ::open(p.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, secret ? 0600 : 0644);
  if (fd < 0) throw std::runtime_error("cannot write " + p.string() + ": " + std::strerror(errno));
  if (secret) ::fchmod(fd, 0600);  // an existing file keeps its mode through O_CREAT
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ::close(fd);
      throw std::runtime_error("cannot write " + p.string() + ": " + std::strerror(errno));
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) throw std::runtime_error("cannot write " + p.string() + ": " + std::strerror(errno));
}

std::string read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  if (!f) throw std::runtime_error("cannot read " + p.string());
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::string pem_of(X509* x) {
  Bio b(BIO_new(BIO_s_mem()));
  PEM_write_bio_X509(b.get(), x);
  return bio_text(b.get());
}

std::string pem_of(EVP_PKEY* k) {
  Bio b(BIO_new(BIO_s_mem()));
  PEM_write_bio_PrivateKey(b.get(), k, nullptr, nullptr, 0, nullptr, nullptr);
  return bio_text(b.get());
}

Cert read_cert(const fs::path& p) {
  Bio b(BIO_new_file(p.c_str(), "r"));
  if (!b) throw std::runtime_error("cannot read " + p.string());
  Cert x(PEM_read_bio_X509(b.get(), nullptr, nullptr, nullptr));
  if (!x) fail("no PEM certificate in " + p.string());
  return x;
}

Key read_key(const fs::path& p) {
  Bio b(BIO_new_file(p.c_str(), "r"));
  if (!b) throw std::runtime_error("cannot read " + p.string());
  Key k(PEM_read_bio_PrivateKey(b.get(), nullptr, nullptr, nullptr));
  if (!k) fail("no PEM private key in " + p.string());
  return k;
}

/// Clear-signed S/MIME, as `openssl smime -sign -text` writes and Fast DDS reads
/// (SMIME_read_PKCS7, PKCS7_verify with PKCS7_TEXT).
std::string smime_sign(const std::string& text, X509* signer, EVP_PKEY* key) {
  Bio in(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  const int flags = PKCS7_TEXT | PKCS7_DETACHED | PKCS7_STREAM;
  Pkcs7 p7(PKCS7_sign(signer, key, nullptr, in.get(), flags));
  if (!p7) fail("cannot sign a document");
  Bio out(BIO_new(BIO_s_mem()));
  if (SMIME_write_PKCS7(out.get(), p7.get(), in.get(), flags) != 1) fail("cannot write S/MIME");
  return bio_text(out.get());
}

Store store_of(X509* ca) {
  Store s(X509_STORE_new());
  X509_STORE_add_cert(s.get(), ca);
  return s;
}

/// "" if `cert` chains to the store's CA and is valid now; the reason otherwise.
std::string verify_cert(X509_STORE* store, X509* cert) {
  StoreCtx ctx(X509_STORE_CTX_new());
  X509_STORE_CTX_init(ctx.get(), store, cert, nullptr);
  if (X509_verify_cert(ctx.get()) == 1) return "";
  return X509_verify_cert_error_string(X509_STORE_CTX_get_error(ctx.get()));
}

/// The signed content of an S/MIME file if its signature verifies against the store's CA.
std::string verify_smime(X509_STORE* store, const fs::path& p, std::string* error) {
  Bio in(BIO_new_file(p.c_str(), "r"));
  if (!in) {
    *error = "cannot read " + p.string();
    return "";
  }
  BIO* indata = nullptr;
  Pkcs7 p7(SMIME_read_PKCS7(in.get(), &indata));
  Bio data(indata);
  if (!p7) {
    *error = p.string() + " is not S/MIME: " + ssl_error();
    return "";
  }
  Bio out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store, data.get(), out.get(), PKCS7_TEXT) != 1) {
    *error = p.string() + ": the signature does not verify against the deployment's CA: " + ssl_error();
    return "";
  }
  // S/MIME text is canonical with CRLF line ends.
  std::string text = bio_text(out.get());
  text.erase(std::remove(text.begin(), text.end(), '\r'), text.end());
  return text;
}

// ---- documents ---------------------------------------------------------------------------

std::string xml_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

/// A distinguished-name value with nothing RFC 4514 would escape.
std::string dn_safe(const std::string& s) {
  std::string o;
  for (char c : s) o += (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-') ? c : '_';
  return o;
}

std::string subject_cn(const DeploymentConfig& cfg, const std::string& identity) {
  return dn_safe(cfg.name) + "." + dn_safe(identity);
}

std::string iso_utc(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

constexpr const char* kXsi = "xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\"";

std::string governance_xml(const std::string& protection) {
  const std::string kind = protection == "encrypt" ? "ENCRYPT" : protection == "sign" ? "SIGN" : "NONE";
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
    << "<dds " << kXsi << " xsi:noNamespaceSchemaLocation=\"omg_shared_ca_domain_governance.xsd\">\n"
    << "  <domain_access_rules>\n"
    << "    <domain_rule>\n"
    << "      <domains><id_range><min>0</min><max>232</max></id_range></domains>\n"
    << "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
    << "      <enable_join_access_control>true</enable_join_access_control>\n"
    << "      <discovery_protection_kind>" << kind << "</discovery_protection_kind>\n"
    << "      <liveliness_protection_kind>" << kind << "</liveliness_protection_kind>\n"
    << "      <rtps_protection_kind>NONE</rtps_protection_kind>\n"
    << "      <topic_access_rules>\n"
    << "        <topic_rule>\n"
    << "          <topic_expression>*</topic_expression>\n"
    << "          <enable_discovery_protection>true</enable_discovery_protection>\n"
    << "          <enable_liveliness_protection>false</enable_liveliness_protection>\n"
    << "          <enable_read_access_control>true</enable_read_access_control>\n"
    << "          <enable_write_access_control>true</enable_write_access_control>\n"
    << "          <metadata_protection_kind>" << kind << "</metadata_protection_kind>\n"
    << "          <data_protection_kind>" << kind << "</data_protection_kind>\n"
    << "        </topic_rule>\n"
    << "      </topic_access_rules>\n"
    << "    </domain_rule>\n"
    << "  </domain_access_rules>\n"
    << "</dds>\n";
  return o.str();
}

std::string permissions_xml(const std::string& subject, const std::string& identity,
                            const TopicGrants& g, std::time_t from, std::time_t to) {
  std::ostringstream o;
  auto rule = [&](const char* what, const std::vector<std::string>& topics) {
    if (topics.empty()) return;
    o << "        <" << what << ">\n          <topics>\n";
    for (const auto& t : topics) o << "            <topic>" << xml_escape(t) << "</topic>\n";
    // Every run's partition (the launcher names one per run).
    o << "          </topics>\n          <partitions><partition>*</partition></partitions>\n"
      << "        </" << what << ">\n";
  };
  o << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
    << "<dds " << kXsi << " xsi:noNamespaceSchemaLocation=\"omg_shared_ca_permissions.xsd\">\n"
    << "  <permissions>\n"
    << "    <grant name=\"" << xml_escape(identity) << "\">\n"
    << "      <subject_name>CN=" << subject << "</subject_name>\n"
    << "      <validity><not_before>" << iso_utc(from) << "</not_before><not_after>" << iso_utc(to)
    << "</not_after></validity>\n"
    << "      <allow_rule>\n"
    << "        <domains><id_range><min>0</min><max>232</max></id_range></domains>\n";
  rule("publish", g.publish);
  rule("subscribe", g.subscribe);
  o << "      </allow_rule>\n"
    << "      <default>DENY</default>\n"
    << "    </grant>\n"
    << "  </permissions>\n"
    << "</dds>\n";
  return o.str();
}

std::string expected_grants_text(const Assembly& a) {
  return "protection " + a.config().security.protection + "\n" + grants_text(security_grants(a));
}

fs::path identity_dir(const std::string& dir, const std::string& identity) { return fs::path(dir) / identity; }

}  // namespace

std::map<std::string, TopicGrants> security_grants(const Assembly& a) {
  const DeploymentConfig& cfg = a.config();
  std::map<std::string, std::string> process_of;
  for (const auto& [p, comps] : cfg.processes)
    for (const auto& c : comps) process_of[c] = p;
  std::map<std::string, std::set<std::string>> pub, sub;
  auto grant = [&](std::map<std::string, std::set<std::string>>& m, const std::string& component,
                   const std::string& topic) {
    m[kAllIdentity].insert(topic);
    if (auto it = process_of.find(component); it != process_of.end()) m[it->second].insert(topic);
  };
  for (const auto& [name, t] : a.topics()) {
    for (const auto& w : t.writers) grant(pub, w.first, name);
    for (const auto& r : t.readers) grant(sub, r.first, name);
  }
  // The framework's own endpoints: every container writes its health; in a multi-process
  // lockstep run each follows the master's ticks and acknowledges them.
  pub[kAllIdentity].insert(kHealth);
  sub[kAllIdentity];
  for (const auto& [p, comps] : cfg.processes) {
    pub[p].insert({kHealth, kAck});
    sub[p].insert(kTick);
  }
  if (!cfg.processes.empty()) {
    pub[kLauncherIdentity].insert(kTick);
    sub[kLauncherIdentity].insert(kAck);
  }
  sub[kObserverIdentity].insert("*");
  pub[kObserverIdentity];
  std::map<std::string, TopicGrants> out;
  for (auto& [id, topics] : pub) out[id].publish.assign(topics.begin(), topics.end());
  for (auto& [id, topics] : sub) out[id].subscribe.assign(topics.begin(), topics.end());
  return out;
}

std::string grants_text(const std::map<std::string, TopicGrants>& grants) {
  std::string s;
  for (const auto& [id, g] : grants) {
    for (const auto& t : g.publish) s += id + " publish " + t + "\n";
    for (const auto& t : g.subscribe) s += id + " subscribe " + t + "\n";
  }
  return s;
}

std::string security_init(const Assembly& a, const SecurityInitOptions& opts) {
  const DeploymentConfig& cfg = a.config();
  if (opts.valid_days < 1 || opts.valid_days > 36500)
    throw std::runtime_error("--days: expected 1 to 36500, found " + std::to_string(opts.valid_days));
  const fs::path dir = fs::absolute(opts.dir);
  fs::create_directories(dir);
  std::ostringstream report;
  Key ca_key;
  Cert ca;
  if (!opts.new_ca && fs::exists(dir / "ca.pem") && !fs::exists(dir / "ca_key.pem"))
    throw std::runtime_error((dir / "ca.pem").string() +
                             " has no ca_key.pem beside it: put the authority's key there to sign with it, "
                             "or pass --new-ca for a new authority");
  if (!opts.new_ca && fs::exists(dir / "ca.pem")) {
    ca = read_cert(dir / "ca.pem");
    ca_key = read_key(dir / "ca_key.pem");
    report << "kept the certificate authority in " << (dir / "ca.pem").string() << "\n";
  } else {
    ca_key = make_key();
    ca = make_cert(ca_key.get(), dn_safe(cfg.name) + " deployment CA", nullptr, nullptr, true,
                   opts.valid_days);
    write_file(dir / "ca_key.pem", pem_of(ca_key.get()), true);
    write_file(dir / "ca.pem", pem_of(ca.get()));
    report << "made a certificate authority: " << (dir / "ca.pem").string() << "\n";
  }
  const std::string gov = governance_xml(cfg.security.protection);
  write_file(dir / "governance.xml", gov);
  write_file(dir / "governance.p7s", smime_sign(gov, ca.get(), ca_key.get()));
  const auto grants = security_grants(a);
  const std::time_t now = std::time(nullptr);
  const std::time_t until = now + static_cast<std::time_t>(opts.valid_days) * 86400;
  for (const auto& [id, g] : grants) {
    const fs::path d = identity_dir(dir.string(), id);
    const std::string cn = subject_cn(cfg, id);
    Key k = make_key();
    Cert c = make_cert(k.get(), cn, ca.get(), ca_key.get(), false, opts.valid_days);
    write_file(d / "key.pem", pem_of(k.get()), true);
    write_file(d / "cert.pem", pem_of(c.get()));
    const std::string perm = permissions_xml(cn, id, g, now - 3600, until);
    write_file(d / "permissions.xml", perm);
    write_file(d / "permissions.p7s", smime_sign(perm, ca.get(), ca_key.get()));
    report << "identity " << id << ": publishes " << g.publish.size() << ", subscribes "
           << (g.subscribe.size() == 1 && g.subscribe[0] == "*" ? std::string("every topic")
                                                                   : std::to_string(g.subscribe.size()))
           << "\n";
  }
  write_file(dir / kGrantsFile, expected_grants_text(a));
  report << "valid for " << opts.valid_days << " days; protection: " << cfg.security.protection << "\n";
  return report.str();
}

void check_security(const Assembly& a, Diagnostics& diags) {
  const DeploymentConfig& cfg = a.config();
  if (!cfg.security.enabled || cfg.security.dir.empty()) return;
  const SourceLoc& loc = cfg.security.dir_loc;
  const std::string key = "security.dir";
  const std::string remake = "; run `ocp security init " + cfg.file + "` to make them";
  const fs::path dir(cfg.security.dir);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    diags.add(loc, key, "a directory made by `ocp security init`" + remake,
              "no directory " + dir.string());
    return;
  }
  const fs::path grants_file = dir / kGrantsFile;
  const std::string want = expected_grants_text(a);
  std::string have;
  try {
    have = read_file(grants_file);
  } catch (const std::exception&) {
    diags.add(loc, key, "the files of `ocp security init`" + remake, "no " + grants_file.string());
    return;
  }
  if (have != want) {
    // The first line that differs says what changed.
    std::istringstream h(have), w(want);
    std::set<std::string> hl, wl;
    for (std::string l; std::getline(h, l);) hl.insert(l);
    for (std::string l; std::getline(w, l);) wl.insert(l);
    // A process's line says more than the single-process identity's: those first.
    auto first_missing = [](const std::set<std::string>& a, const std::set<std::string>& b) {
      std::string first;
      for (const auto& l : a) {
        if (b.count(l)) continue;
        if (l[0] != '_') return l;
        if (first.empty()) first = l;
      }
      return first;
    };
    std::string what;
    if (const std::string l = first_missing(wl, hl); !l.empty())
      what = "the wiring now needs '" + l + "', which the permissions do not grant";
    else if (const std::string g = first_missing(hl, wl); !g.empty())
      what = "the permissions grant '" + g + "', which the wiring no longer uses";
    diags.add(loc, key, "permissions made for this deployment's wiring" + remake, what);
    return;
  }
  try {
    Cert ca = read_cert(dir / "ca.pem");
    Store store = store_of(ca.get());
    if (const std::string e = verify_cert(store.get(), ca.get()); !e.empty()) {
      diags.add(loc, key, "a valid certificate authority" + remake, (dir / "ca.pem").string() + ": " + e);
      return;
    }
    std::string error;
    const std::string gov = verify_smime(store.get(), dir / "governance.p7s", &error);
    if (!error.empty()) {
      diags.add(loc, key, "a governance document signed by the deployment's CA" + remake, error);
      return;
    }
    if (gov.find(governance_xml(cfg.security.protection)) == std::string::npos)
      diags.add(loc, key, "a governance document for protection " + cfg.security.protection + remake,
                "another governance document in " + (dir / "governance.p7s").string());
    for (const auto& [id, g] : security_grants(a)) {
      const fs::path d = identity_dir(dir.string(), id);
      Cert c = read_cert(d / "cert.pem");
      if (const std::string e = verify_cert(store.get(), c.get()); !e.empty()) {
        diags.add(loc, key, "identity certificates valid now and signed by the deployment's CA" + remake,
                  (d / "cert.pem").string() + ": " + e);
        continue;
      }
      if (!fs::exists(d / "key.pem"))
        diags.add(loc, key, "a private key per identity" + remake, "no " + (d / "key.pem").string());
      error.clear();
      const std::string perm = verify_smime(store.get(), d / "permissions.p7s", &error);
      if (!error.empty()) {
        diags.add(loc, key, "permissions signed by the deployment's CA" + remake, error);
        continue;
      }
      const auto nb = perm.find("<not_after>");
      if (nb != std::string::npos && perm.compare(nb + 11, 19, iso_utc(std::time(nullptr))) < 0)
        diags.add(loc, key, "permissions in their validity period" + remake,
                  (d / "permissions.p7s").string() + " expired at " + perm.substr(nb + 11, 19));
    }
  } catch (const std::exception& e) {
    diags.add(loc, key, "the files of `ocp security init`" + remake, e.what());
  }
}

namespace {

void fill_identity(const fs::path& dir, const std::string& identity, DdsOptions& opts) {
  const fs::path abs = fs::absolute(dir);
  opts.security.ca = (abs / "ca.pem").string();
  opts.security.governance = (abs / "governance.p7s").string();
  const fs::path d = abs / identity;
  opts.security.certificate = (d / "cert.pem").string();
  opts.security.private_key = (d / "key.pem").string();
  opts.security.permissions = (d / "permissions.p7s").string();
}

}  // namespace

void apply_security(const DeploymentConfig& cfg, const std::string& identity, DdsOptions& opts) {
  if (!cfg.security.enabled) return;
  fill_identity(cfg.security.dir, identity, opts);
}

void apply_observer_security(const std::string& dir, DdsOptions& opts) {
  fill_identity(dir, kObserverIdentity, opts);
}

}  // namespace ocp
