// The input port's buffer rules, without DDS: a ReaderBackend fed from a vector stands in for
// the DataReader (the DDS paths are covered by lockstep_test and distributed_test).
#include <ocp/msg/signal_traits.hpp>
#include <ocp/port.hpp>

#include <gtest/gtest.h>

#include <cstring>
#include <deque>

namespace ocp::test {
namespace {

class VectorBackend final : public detail::ReaderBackend {
 public:
  std::deque<msg::Signal> waiting;
  std::size_t available() override { return waiting.size(); }
  bool take(void* sample) override {
    if (waiting.empty()) return false;
    *static_cast<msg::Signal*>(sample) = waiting.front();
    waiting.pop_front();
    return true;
  }
};

msg::Signal signal(TimeNs stamp, std::uint64_t seq, double v) {
  msg::Signal s;
  s.header().stamp_ns(stamp);
  s.header().seq(seq);
  s.value()[0] = v;
  return s;
}

struct Fixture {
  detail::PortClock clock;
  detail::InputPort<msg::Signal> port;
  VectorBackend* backend;
  explicit Fixture(InputPolicy policy, std::size_t depth = 64)
      : port(detail::PortInfo{.name = "in", .type_name = "ocp::msg::Signal", .policy = policy,
                              .depth = depth},
             &clock) {
    auto b = std::make_unique<VectorBackend>();
    backend = b.get();
    port.bind(std::move(b));
  }
};

TEST(InputPort, LatestSeesOnlySamplesStampedBeforeNow) {
  Fixture f(InputPolicy::kLatest);
  f.backend->waiting = {signal(10, 0, 1.0), signal(20, 1, 2.0), signal(30, 2, 3.0)};
  f.clock.now_ns = 25;
  EXPECT_EQ(f.port.drain(), 3u);
  ASSERT_NE(f.port.latest(), nullptr);
  EXPECT_EQ(f.port.latest()->value.value()[0], 2.0);
  f.clock.now_ns = 31;
  EXPECT_EQ(f.port.latest()->value.value()[0], 3.0);
  EXPECT_EQ(f.port.dropped(), 0u);
}

TEST(InputPort, LateSampleIsSortedIntoPlace) {
  Fixture f(InputPolicy::kQueue);
  f.backend->waiting = {signal(30, 2, 3.0), signal(10, 0, 1.0), signal(20, 1, 2.0)};
  f.clock.now_ns = 100;
  f.port.drain();
  const auto all = f.port.take();
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[0].value()[0], 1.0);
  EXPECT_EQ(all[1].value()[0], 2.0);
  EXPECT_EQ(all[2].value()[0], 3.0);
}

TEST(InputPort, QueueDropsOldestBeyondDepthAndCounts) {
  Fixture f(InputPolicy::kQueue, 4);
  for (int i = 0; i < 10; ++i) f.backend->waiting.push_back(signal(i, i, i));
  f.clock.now_ns = 100;
  f.port.drain();
  const auto all = f.port.take();
  ASSERT_EQ(all.size(), 4u);
  EXPECT_EQ(all.front().value()[0], 6.0);
  EXPECT_EQ(f.port.dropped(), 6u);
}

// Samples stamped far in the future fill a queue; the samples due now still get through (70
// such ground commands made every real one drop).
TEST(InputPort, FutureStampedSamplesCannotStarveAQueue) {
  Fixture f(InputPolicy::kQueue, 8);
  f.clock.now_ns = 1'000;
  for (int i = 0; i < 70; ++i) f.backend->waiting.push_back(signal(1'000'000'000'000 + i, i, -1.0));
  f.port.drain();
  for (int i = 0; i < 3; ++i) f.backend->waiting.push_back(signal(900 + i, 100 + i, i));
  f.port.drain();
  const auto due = f.port.take();
  ASSERT_EQ(due.size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(due[static_cast<std::size_t>(i)].value()[0], i);
  EXPECT_EQ(f.port.future_rejected(), 70u);  // 1000 s ahead: refused on arrival
  EXPECT_EQ(f.port.dropped(), 0u);
  // Within the bound (a writer a few seconds ahead) they wait, and past the depth the furthest
  // go first: the samples due now still come.
  for (int i = 0; i < 70; ++i) f.backend->waiting.push_back(signal(1'000 + 9'000'000'000 + i, 200 + i, -1.0));
  f.port.drain();
  for (int i = 0; i < 3; ++i) f.backend->waiting.push_back(signal(950 + i, 300 + i, 10 + i));
  f.port.drain();
  const auto again = f.port.take();
  ASSERT_EQ(again.size(), 3u);
  EXPECT_EQ(again[0].value()[0], 10.0);
  EXPECT_EQ(f.port.dropped(), 70u - 5u);  // 5 future ones kept beside the 3 due
  EXPECT_EQ(f.port.future_rejected(), 70u);
}

TEST(InputPort, SamplesStampedBeyondTheBoundAreRefusedAndCounted) {
  for (const InputPolicy policy : {InputPolicy::kLatest, InputPolicy::kQueue}) {
    Fixture f(policy);
    f.clock.now_ns = 5'000'000'000;
    const TimeNs bound = detail::InputPortBase::kMaxFutureNs;
    f.backend->waiting = {signal(f.clock.now_ns + bound, 0, 1.0), signal(f.clock.now_ns + bound + 1, 1, 2.0)};
    EXPECT_EQ(f.port.drain(), 2u);  // both taken from the reader
    EXPECT_EQ(f.port.future_rejected(), 1u);
    f.clock.now_ns += bound + 10;
    ASSERT_NE(f.port.latest(), nullptr);
    EXPECT_EQ(f.port.latest()->value.value()[0], 1.0);  // the one at the bound stayed
  }
}

// A writer whose clock runs ahead (samples never become visible) must not grow the buffer
// without bound; an earlier benchmark did exactly that by holding time constant.
TEST(InputPort, LatestBoundsSamplesStampedInTheFuture) {
  Fixture f(InputPolicy::kLatest);
  f.clock.now_ns = 0;
  for (int i = 0; i < 1000; ++i) {
    f.backend->waiting.push_back(signal(1'000 + i, i, i));
    f.port.drain();
  }
  EXPECT_EQ(f.port.dropped(), 1000u - 256u);
  f.clock.now_ns = 1'000'000;
  ASSERT_NE(f.port.latest(), nullptr);
  EXPECT_EQ(f.port.latest()->value.value()[0], 999.0);
}

}  // namespace
}  // namespace ocp::test
