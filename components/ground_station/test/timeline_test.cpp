#include "timeline.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace ocp::gs {
namespace {

Event event(double at, EventKind k, std::uint32_t id) {
  Event e;
  e.at_s = at;
  e.kind = k;
  e.id = id;
  return e;
}

TEST(Timeline, IssuesEachEventOnceInTimeOrderStably) {
  Timeline t({event(5, EventKind::kStopComponent, 1), event(1, EventKind::kStartComponent, 2),
              event(5, EventKind::kEndMission, 3)});
  EXPECT_TRUE(t.due(0.5, std::nullopt).empty());
  auto d = t.due(1.0, std::nullopt);  // at_s <= t: due exactly at its time
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].id, 2u);
  EXPECT_TRUE(t.due(4.9, std::nullopt).empty());
  d = t.due(10.0, std::nullopt);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0].id, 1u);  // same time: timeline order kept
  EXPECT_EQ(d[1].id, 3u);
  EXPECT_TRUE(t.due(20.0, std::nullopt).empty());
  EXPECT_EQ(t.pending(), 0u);
}

TEST(Timeline, RelativeObstacleWaitsForTheUavAndIsPlacedAhead) {
  Event e = event(2, EventKind::kPopupObstacle, 1);
  e.relative_to_uav = true;
  e.args[0] = 300;  // ahead
  e.args[1] = 50;   // right
  e.args[2] = 40;   // radius
  Timeline t({e, event(3, EventKind::kEndMission, 2)});
  EXPECT_TRUE(t.due(4.0, std::nullopt).empty());
  EXPECT_TRUE(t.waiting_for_uav());
  EXPECT_EQ(t.pending(), 2u);  // the later event waits behind it
  // Heading east (psi = 90 deg): ahead is +east, right is -north.
  const UavPose uav{100, 200, 150, std::numbers::pi / 2};
  const auto d = t.due(4.0, uav);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_NEAR(d[0].args[0], 100 - 50, 1e-12);
  EXPECT_NEAR(d[0].args[1], 200 + 300, 1e-12);
  EXPECT_EQ(d[0].args[2], 40);
  EXPECT_FALSE(t.waiting_for_uav());
}

TEST(PointAhead, NorthHeading) {
  const auto p = point_ahead(UavPose{0, 0, 0, 0}, 10, 2);
  EXPECT_NEAR(p[0], 10, 1e-12);
  EXPECT_NEAR(p[1], 2, 1e-12);
}

TEST(ObstacleMap, PlaceReplaceRemoveAndMove) {
  ObstacleMap m;
  m.place({1, 0, 0, 1, -2, 10, 5.0});
  m.place({2, 50, 50, 0, 0, 5, 0.0});
  m.place({2, 60, 60, 0, 0, 6, 0.0});  // same id replaces
  auto at = m.at(7.0);
  ASSERT_EQ(at.size(), 2u);
  EXPECT_NEAR(at[0].north_m, 2.0, 1e-12);
  EXPECT_NEAR(at[0].east_m, -4.0, 1e-12);
  EXPECT_EQ(at[1].radius_m, 6);
  EXPECT_TRUE(m.remove(1));
  EXPECT_FALSE(m.remove(1));
  EXPECT_EQ(m.size(), 1u);
}

TEST(EventKinds, NamesRoundTrip) {
  for (std::size_t i = 0; i < event_kind_names().size(); ++i) {
    const auto k = event_kind_from_name(event_kind_names()[i]);
    ASSERT_TRUE(k);
    EXPECT_EQ(static_cast<std::size_t>(*k), i);
  }
  EXPECT_FALSE(event_kind_from_name("popup"));
}

}  // namespace
}  // namespace ocp::gs
