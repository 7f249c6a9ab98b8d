// The built-in segment types, each a unit of its own (sim/segments/*.cpp), registered by
// sim/segment_registry.cpp in this order.
#pragma once

#include "amfce/sim/segment.hpp"

namespace amfce::segments {

SegmentKind takeoff();  // basic.cpp: climb on a quintic to `altitude`
SegmentKind hold();     // basic.cpp: come to rest where the reference is
SegmentKind goTo();     // basic.cpp: a quintic to `position`, `yaw_deg`
SegmentKind step();     // basic.cpp: a step of the reference by `offset`, `yaw_deg`, then a hold
SegmentKind saw();      // basic.cpp: the saw on or off, a hold of no length
SegmentKind land();     // basic.cpp: descend on a quintic below the resting height
SegmentKind circle();   // circle.cpp: laps around `center`, nose at it
SegmentKind cut();      // cut.cpp: approach, contact, feed, release (Section 4.4)

}  // namespace amfce::segments
