name: pirouette
description: "take off, one full turn in place with the pirouette segment of pirouette.cpp, land"
mission:
  - {type: takeoff, altitude: 2.0, duration: 5.0}
  - {type: hold, duration: 2.0}
  - {type: pirouette, yaw_deg: 360, duration: 10.0}
  - {type: hold, duration: 2.0}
  - {type: land, duration: 5.0}
