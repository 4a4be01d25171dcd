// Run-time registry of every IDL type linked into the program: name -> type support and the
// self-contained IDL text (includes inlined), which the recorder stores as the MCAP schema
// and `ocp echo` uses to print a sample.
#pragma once

#include <ocp/type_support.hpp>

#include <fastdds/dds/topic/TopicDataType.hpp>

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace ocp {

struct TypeInfo {
  std::string name;          ///< "ocp::msg::SensorReport"
  std::string idl_file;      ///< "vehicle.idl"
  std::string idl_text;      ///< the IDL document, includes inlined
  std::function<eprosima::fastdds::dds::TopicDataType*()> make_type_support;  ///< new'ed
};

class TypeRegistry {
 public:
  static TypeRegistry& instance();
  void add(TypeInfo info);
  const TypeInfo* find(const std::string& name) const;
  std::vector<std::string> names() const;

 private:
  std::map<std::string, TypeInfo> types_;
};

/// Static registration helper used by the generated <stem>_registry.cpp files.
template <class T>
struct TypeRegistrar {
  explicit TypeRegistrar(const char* idl_text) {
    TypeRegistry::instance().add(TypeInfo{
        TypeSupport<T>::kName, TypeSupport<T>::kIdlFile, idl_text,
        [] { return static_cast<eprosima::fastdds::dds::TopicDataType*>(
                 new typename TypeSupport<T>::PubSubType()); }});
  }
};

}  // namespace ocp
