// Compile-time link between a generated IDL type and its Fast DDS TopicDataType.
// Specializations are generated per IDL file (<ocp/msg/<stem>_traits.hpp>) by ocp_add_idl().
#pragma once

namespace ocp {

/// TypeSupport<T>::PubSubType is the fastddsgen TopicDataType of T; kName its IDL name
/// ("ocp::msg::SensorReport"); kIdlFile the IDL file that declares it.
template <class T>
struct TypeSupport;

}  // namespace ocp
