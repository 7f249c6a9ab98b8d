vehicle:
  mass: 20
  inertia: [1, 2, 3]
controller:
  gains:
    x: {k2: 1.2}
