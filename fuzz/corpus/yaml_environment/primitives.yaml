description: "every primitive once"
vehicle_radius: 0.05
bounds: {min: [-1, -1, -1], max: [2, 2, 2]}
start: [-0.8, 0.5, 0.5]
goal: [1.8, 0.5, 0.5]
waypoints: [[0.5, 1.8, 0.5]]
seeds: [[0.5, -0.8, 0.5]]
obstacles:
  - {name: b, type: box, center: [0.5, 0.5, 0.5], size: [0.2, 0.3, 0.4], rpy: [0.1, 0.2, 0.3]}
  - {name: c, type: cylinder, from: [0, 0, 0], to: [0, 0, 1], radius: 0.05, sides: 8}
  - {name: s, type: sphere, center: [1, 1, 1], radius: 0.1}
  - name: h
    type: hull
    points: [[1, 0, 0], [1.2, 0, 0], [1, 0.2, 0], [1, 0, 0.2]]
