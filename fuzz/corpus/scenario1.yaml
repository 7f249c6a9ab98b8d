mission:
  - {type: takeoff, altitude: 2, duration: 3}
  - {type: hold, duration: 1}
  - {type: land, duration: 2}
