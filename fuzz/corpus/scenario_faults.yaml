mission:
  - {type: takeoff, altitude: 2, duration: 3}
  - {type: saw, on: true}
  - {type: cut, timeout: 5}
  - {type: land, duration: 2}
faults:
  - {type: rotor_loss, rotor: 1, loss: 0.3, after_contact: 1}
  - {type: rotor_stuck, rotor: 5, at: 2, duration: 0.5}
  - {type: saw_jam, scale: 20, after_contact: 0.5}
  - {type: branch_break, after_contact: 2}
  - {type: contact_loss, after_contact: 1, duration: 0.3}
  - {type: gust, speed: 4, direction_deg: 90, at: 1}
  - {type: sensor_noise, position: 0.005, attitude_deg: 0.2, rate: 0.01, seed: 3, at: 0}
  - {type: sensor_bias, position: [0, 0.01, 0], attitude_deg: [1, 0, 0], at: 0}
  - {type: estimate_delay, delay: 0.005, at: 0}
  - {type: dropped_step, steps: 5, at: 2}
