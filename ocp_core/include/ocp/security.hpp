// DDS Security for a deployment: Fast DDS's built-in plugins (PKI-DH authentication,
// Access-Permissions access control, AES-GCM-GMAC cryptography), with the documents they need
// made from the descriptor by `ocp security init`.
//
// One certificate authority per deployment signs every identity certificate, the governance
// document and every permissions document. Each participant of a run has an identity:
//
//   <process>    the container of that process in a multi-process run
//   _all         the one container of a single-process run (every component)
//   _launcher    the lockstep clock master of a multi-process run
//   _observer    `ocp topics`, `ocp echo`, `ocp record` with --security
//
// and its permissions grant it exactly the topics its endpoints use: a process may publish the
// topics its components write (and the framework's health and clock acknowledgements), and
// subscribe to those they read. docs/security.md describes the files and the threat model.
#pragma once

#include <ocp/error.hpp>

#include <map>
#include <string>
#include <vector>

namespace ocp {

class Assembly;
struct DdsOptions;
struct DeploymentConfig;

/// What one identity may publish and subscribe to (topic names, sorted, unique; "*" for all).
struct TopicGrants {
  std::vector<std::string> publish;
  std::vector<std::string> subscribe;
  bool operator==(const TopicGrants&) const = default;
};

inline constexpr const char* kAllIdentity = "_all";
inline constexpr const char* kLauncherIdentity = "_launcher";
inline constexpr const char* kObserverIdentity = "_observer";

/// Identity name -> grants, derived from the assembled deployment's wiring.
std::map<std::string, TopicGrants> security_grants(const Assembly& assembly);

/// The text of the grants file kept beside the documents (one "identity publish|subscribe topic"
/// line each): what `ocp validate` compares against the current wiring.
std::string grants_text(const std::map<std::string, TopicGrants>& grants);

struct SecurityInitOptions {
  std::string dir;         ///< output directory
  int valid_days = 365;    ///< certificates and permissions
  bool new_ca = false;     ///< make a new authority even if `dir` holds one
};

/// Writes the CA (kept if `dir` already has one, unless new_ca), the identities, governance and
/// permissions for `assembly`'s deployment. Returns a short report; throws std::runtime_error.
std::string security_init(const Assembly& assembly, const SecurityInitOptions& opts);

/// Checks the deployment's `security.dir` before anything starts: every identity the run needs
/// has its files, the certificates and signed documents verify against the deployment's CA and
/// are in their validity period, and the grants equal those of the current wiring. Problems go
/// to `diags`, located at the `security.dir` key.
void check_security(const Assembly& assembly, Diagnostics& diags);

/// The Fast DDS properties for `identity` of a secured deployment (no-op when security is off).
void apply_security(const DeploymentConfig& cfg, const std::string& identity, DdsOptions& opts);

/// The observer identity of a directory made by `ocp security init`, for the tools.
void apply_observer_security(const std::string& dir, DdsOptions& opts);

}  // namespace ocp
