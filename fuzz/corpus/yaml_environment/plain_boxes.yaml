description: voxel boxes one flow map a line, as building_yaml.py writes them (the plain reader)
vehicle_radius: 0.05
bounds: {min: [0, 0, 0], max: [1.0, 1.0, 1.0]}
start: [0.8, 0.8, 0.8]
goal: [0.8, 0.2, 0.8]
obstacles:
  - {name: v0, type: box, center: [0.0500, 0.0500, 0.0500], size: [0.1000, 0.1000, 0.1000]}
  - {name: v1, type: box, center: [0.0500, 0.0500, 0.1500], size: [0.1000, 0.1000, 0.1000]}
  - {name: v2, type: box, center: [0.1500, 0.0500, 0.0500], size: [1e-1, 0.1, 0.1], rpy: [0, 0, 0.3]}
  - {name: p0, type: cylinder, from: [0.5, 0.5, 0], to: [0.5, 0.5, 1], radius: 0.02}
