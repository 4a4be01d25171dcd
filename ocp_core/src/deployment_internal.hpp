// Descriptor loading and validation, in three files that share the declarations below:
//   descriptor_tree.cpp   the descriptor's tree: a file, the bases it extends, --set overrides
//   deployment_parse.cpp  parse_deployment: the tree into a DeploymentConfig, one function per
//                         top-level section
//   assembly.cpp          Assembly::build: the components constructed, ports bound to topics,
//                         tasks' rates checked; describe_instance
// Every check runs before anything starts; every problem is reported with the
// file:line:column of the text that causes it.
#pragma once

#include <string>
#include <vector>

namespace ocp::deployment_internal {

/// The descriptor's top-level keys (a --set path that starts with none of them is a
/// component's: "components." is implied).
extern const std::vector<std::string> kTopKeys;

std::string join(const std::vector<std::string>& v, const std::string& sep = ", ");

}  // namespace ocp::deployment_internal
