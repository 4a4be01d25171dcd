// The IDL subset parser and CDR decoder, against the generated Fast DDS type support: a sample
// serialized by fastddsgen's code decodes to the values it was filled with.
#include <ocp/idl_cdr.hpp>
#include <ocp/msg/health_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>
#include <ocp/type_registry.hpp>

#include <fastdds/rtps/common/SerializedPayload.h>

#include <gtest/gtest.h>

namespace ocp {
namespace {

template <class T>
std::string decode_yaml(T& sample) {
  const TypeInfo* ti = TypeRegistry::instance().find(TypeSupport<T>::kName);
  std::unique_ptr<eprosima::fastdds::dds::TopicDataType> ts(ti->make_type_support());
  eprosima::fastrtps::rtps::SerializedPayload_t payload(ts->getSerializedSizeProvider(&sample)());
  EXPECT_TRUE(ts->serialize(&sample, &payload));
  const idl::Schema schema = idl::Schema::parse(ti->idl_text);
  return idl::to_yaml(idl::decode(schema, TypeSupport<T>::kName, payload.data, payload.length));
}

TEST(IdlCdr, EveryRegisteredTypeParses) {
  for (const auto& name : TypeRegistry::instance().names()) {
    const idl::Schema s = idl::Schema::parse(TypeRegistry::instance().find(name)->idl_text);
    EXPECT_NE(s.find(name), nullptr) << name;
  }
}

TEST(IdlCdr, DecodesPrimitivesArraysAndAlignmentLikeFastCdr) {
  msg::SensorReport r;
  r.header().stamp_ns(-12345);
  r.header().seq(7);
  r.header().source_id(99);
  r.valid_mask(msg::kSensorGyro | msg::kSensorGps);
  r.gyro_radps({0.5, -0.25, 1e-300});
  r.airspeed_mps(25.125);
  r.gps_stamp_ns(42);
  const std::string y = decode_yaml(r);
  EXPECT_NE(y.find("header:\n  stamp_ns: -12345\n  seq: 7\n  source_id: 99\nvalid_mask: 17\n"), std::string::npos) << y;
  EXPECT_NE(y.find("gyro_radps: [0.5, -0.25, 1e-300]\n"), std::string::npos) << y;
  EXPECT_NE(y.find("airspeed_mps: 25.125\n"), std::string::npos) << y;
  EXPECT_NE(y.find("gps_stamp_ns: 42\n"), std::string::npos) << y;
}

TEST(IdlCdr, DecodesStringsSequencesOfStructsAndNestedSequences) {
  msg::Health h;
  h.component_name("plant");
  h.status(msg::kHealthDegraded);
  msg::TaskHealth t;
  t.name("step");
  t.rate_hz(100);
  t.count(3);
  h.tasks().push_back(t);
  h.counter_names().push_back("fallbacks");
  h.counter_values().push_back(-2);
  h.message("say \"hi\"");
  const std::string y = decode_yaml(h);
  EXPECT_NE(y.find("component_name: \"plant\"\n"), std::string::npos) << y;
  EXPECT_NE(y.find("status: 1\ntasks:\n  - name: \"step\"\n    rate_hz: 100\n"), std::string::npos) << y;
  EXPECT_NE(y.find("    count: 3\n"), std::string::npos) << y;
  EXPECT_NE(y.find("counter_names: [\"fallbacks\"]\ncounter_values: [-2]\n"), std::string::npos) << y;
  EXPECT_NE(y.find("message: \"say \\\"hi\\\"\"\n"), std::string::npos) << y;
}

TEST(IdlCdr, RejectsATruncatedPayload) {
  const idl::Schema s = idl::Schema::parse("module ocp { module msg { struct A { double x; }; }; };");
  const std::uint8_t bytes[] = {0, 1, 0, 0, 1, 2};
  EXPECT_THROW(idl::decode(s, "ocp::msg::A", bytes, sizeof bytes), std::runtime_error);
}

TEST(IdlCdr, UnknownTypeNamesTheLine) {
  try {
    idl::Schema::parse("module m {\nstruct A {\n  Foo f;\n};\n};");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "IDL line 3: unknown type 'Foo'");
  }
}

// Found by fuzz/idl_cdr_fuzz.cpp: a constant's value that is no number (or out of range) let
// std::stoull's exception escape the documented std::runtime_error (an MCAP file's schema is
// untrusted input to `ocp echo` and the MCAP tools).
TEST(IdlCdr, AConstantThatIsNoNumberNamesTheLine) {
  for (const char* value : {"x", "99999999999999999999999"}) {
    try {
      idl::Schema::parse(std::string("module m {\nconst uint32 k = ") + value + ";\n};");
      FAIL() << value;
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()), std::string("IDL line 2: expected a number, found '") + value + "'");
    }
  }
}

}  // namespace
}  // namespace ocp
